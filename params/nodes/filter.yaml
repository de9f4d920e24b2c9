# Every Telecube node's parameters for the filter demo (launch_py/filter.launch.py).
#   lattice_world --ros-args --params-file params/nodes/filter.yaml
#   module_swarm  --ros-args --params-file params/nodes/filter.yaml
#   gp_node       --ros-args --params-file params/nodes/filter.yaml
# File paths are relative to the working directory or, when installed, to
# share/telecube_nodes/ of the install prefix.
/**/lattice_world:
  ros__parameters:
    task: params/tasks/filter.yaml
    file_roots: ""      # where parameters and services may name files (":"-separated); "": the working directory and the install share
    report_file: ""     # JSON lines for programs (docs/NODES.md "Typed output"); "": none
    seed: 1               # evaluation seed; episode e lays out trial e of it
    episodes: 0           # 0: run episodes until shut down
    ticks: 0              # ticks per episode; 0: the task's
    tick_rate: 10.0        # Hz; 0: as fast as the swarm answers
    tick_deadline: 1.0    # s a module has to answer; a late module does nothing that tick
    wait_for_swarm: 30.0  # s the first tick (and the first after a reset) waits, until a module has answered
    resend_after: 0.25    # s before views are sent again while answers are missing
    start_paused: false   # true: wait for ~/resume or ~/step
    publish_state: true   # world/state and world/markers (world/cost always, every tick)
    state_rate: 0.0       # states a second at most, on average; 0: every tick (30 for big swarms at full speed)
    trace: ""             # a path: write every tick as telecube run --trace does
    frame_id: map         # frame of the RViz markers on world/markers
    queue_depth: 64       # keep-last depth of the per-tick topics (one sample per swarm process a tick, and re-sends)
    publish_clock: true   # simulated time on /clock after every tick (for use_sim_time nodes, rosbag)
    tick_period: 0.1      # simulated seconds per tick
    record: ""            # a path: record the run as a rosbag2 MCAP (Foxglove, ros2 bag play, telecube render)
    overwrite: false      # true: replace an existing record or trace file (else the world refuses to start)
    foxglove_port: 0      # a Foxglove WebSocket server on this port (ws://localhost:PORT: Foxglove, Lichtblick); 0: none
    foxglove_address: 127.0.0.1   # where it listens (0.0.0.0: viewers on other hosts too)
/**/swarm:
  ros__parameters:
    task: params/tasks/filter.yaml   # only to count the modules when 'modules' is empty
    file_roots: ""      # where parameters and services may name files (":"-separated); "": the working directory and the install share
    report_file: ""     # JSON lines for programs (docs/NODES.md "Typed output"); "": none
    modules: ""           # "" = every module of the task; "0-4" (and "5-8" in another process) to split
    primitives: params/primitives/membrane-shouldpass.yaml
    program_file: params/programs/paper-filter.sexp
    program: ""           # program text; overrides program_file when set at run time
    follow_winners: true  # deploy each new winner from gp/winner
    wait_timeout: 0.5     # s (below tick_deadline) to wait for neighbours' gradients and messages each tick
    module_topics: true   # publish mNNN/state per module
    state_rate: 0.0       # mNNN/state a second at most per module, on average; 0: every tick
    queue_depth: 64       # keep-last depth of the per-tick topics (one sample per swarm process and phase)
/**/gp_node:
  ros__parameters:
    task: params/tasks/filter.yaml
    file_roots: ""      # where parameters and services may name files (":"-separated); "": the working directory and the install share
    report_file: ""     # JSON lines for programs (docs/NODES.md "Typed output"); "": none
    primitives: params/primitives/membrane-shouldpass.yaml
    gp: params/gp/default.yaml
    seed: 1
    generations: 30       # 0: the GP settings file's
    population: 0         # 0: the GP settings file's
    linger: true          # keep serving the winner (transient-local) after the run
    wait_for_subscribers: 0.0
    evaluators: true          # also send batches to every evaluator in the namespace
    evaluators_only: false
    evaluator_deadline: 10.0
    batch_seconds: 1.0
    evaluator_check_share: 1.0
    wait_for_evaluators: 0
