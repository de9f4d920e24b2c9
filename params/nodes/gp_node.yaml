# Parameters of gp_node (ROS 2 params-file format):
#   gp_node --ros-args --params-file params/nodes/gp_node.yaml
gp_node:
  ros__parameters:
    task: params/tasks/tunnel.yaml                  # task YAML, relative to the working directory
    file_roots: ""      # where parameters and services may name files (":"-separated); "": the working directory and the install share
    primitives: params/primitives/tunnel-gradient.yaml
    gp: params/gp/default.yaml                      # GP settings; "" for the built-in defaults
    seed: 1
    generations: 0     # 0: the GP settings file's
    population: 0      # 0: the GP settings file's
    linger: true       # after the run, keep serving the winner (transient-local) until SIGINT/SIGTERM
    wait_for_subscribers: 0.0  # seconds to wait for a statistics subscriber before breeding
