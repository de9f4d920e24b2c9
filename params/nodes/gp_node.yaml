# Parameters of gp_node (ROS 2 params-file format):
#   gp_node --ros-args --params-file params/nodes/gp_node.yaml
/**/gp_node:
  ros__parameters:
    task: params/tasks/tunnel.yaml                  # task YAML, relative to the working directory
    file_roots: ""      # where parameters and services may name files (":"-separated); "": the working directory and the install share
    report_file: ""     # JSON lines for programs (docs/NODES.md "Typed output"); "": none
    primitives: params/primitives/tunnel-gradient.yaml
    gp: params/gp/default.yaml                      # GP settings; "" for the built-in defaults
    seed: 1
    generations: 0     # 0: the GP settings file's
    population: 0      # 0: the GP settings file's
    linger: true       # after the run, keep serving the winner (transient-local) until SIGINT/SIGTERM
    wait_for_subscribers: 0.0  # seconds to wait for a statistics subscriber before breeding
    evaluators: true           # also send batches to every evaluator discovered in the namespace
    evaluators_only: false     # true: evaluators only (this host does none of the evaluations)
    evaluator_deadline: 10.0   # seconds a batch is given (plus 3x its expected time) before it is sent again elsewhere
    batch_seconds: 1.0         # most work, at the taker's measured rate, one batch holds
    evaluator_check_share: 1.0  # chance each cost an evaluator answers is evaluated again and compared (its first piece: all)
    wait_for_evaluators: 0     # evaluators to wait for (up to a minute) before the first generation
