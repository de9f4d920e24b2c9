cmake_minimum_required(VERSION 3.10)
project(telecube_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ModuleState.msg"
  "msg/ObjectState.msg"
  "msg/WorldState.msg"
  "msg/NeighborMessage.msg"
  "msg/Gradient.msg"
  "msg/Winner.msg"
  "msg/GpStats.msg"
  "msg/ModuleView.msg"
  "msg/WorldBodies.msg"
  "msg/ModuleDecision.msg"
  "msg/Gradients.msg"
  "msg/NeighborMessages.msg"
  "msg/ModuleDecisions.msg"
  "srv/Reset.srv"
  "srv/Step.srv"
  "action/Evaluate.action"
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
