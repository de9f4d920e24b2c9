# Parameters of evaluator (ROS 2 params-file format). Each evaluator names
# itself evaluator_<host>_<pid>, so the section is `/**` (every node):
#   evaluator --ros-args --params-file params/nodes/evaluator.yaml
/**:
  ros__parameters:
    task: ""           # a task file to serve only (with primitives); "": any task a goal carries
    primitives: ""     # a primitive set to serve only (with task); "": any set a goal carries
    budget: 10000      # the interpreter budget served with task and primitives (params/gp/*.yaml budget)
    threads: 0         # threads to evaluate on; 0: every core
    max_goal_seconds: 60.0  # the longest one goal is worked on; then it is aborted with the reason
    file_roots: ""     # where parameters may name files (":"-separated); "": the working directory and the install share
    report_file: ""     # JSON lines for programs (docs/NODES.md "Typed output"); "": none
