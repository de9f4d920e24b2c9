<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>telecube_nodes</name>
  <version>0.1.0</version>
  <description>The Telecube ROS 2 node suite: lattice_world (world, physics, sensing, arbitration), module_swarm (one task per module, neighbour messages and gradients over DDS) and gp_node (genetic programming, winners). Written in Rust (ros2-client); built by colcon (colcon-ros-cargo) or installed by nodes/install-ament.sh.</description>
  <maintainer email="telecube@example.org">Telecube developers</maintainer>
  <license>Apache-2.0</license>

  <!-- The patched ros2-client and rustdds sources the cargo build needs (patches/apply). -->
  <build_depend>telecube_patches</build_depend>
  <exec_depend>telecube_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>
