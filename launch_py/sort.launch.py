"""Sorting membrane: carry objects across the slab to the +X end (value above 0.5) or the -X end.

The sort demo: the world (lattice_world), the module swarm (module_swarm, one
tokio task per module) and the GP node (gp_node) breeding controllers; the swarm
deploys each new winner (follow_winners). Every parameter is in
params/nodes/sort.yaml.

    ros2 launch telecube_nodes sort.launch.py      # after nodes/install-ament.sh
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch_ros.actions import Node

PACKAGE = "telecube_nodes"


def generate_launch_description():
    params = os.path.join(get_package_share_directory(PACKAGE), "params", "nodes", "sort.yaml")
    return LaunchDescription([
        Node(package=PACKAGE, executable="lattice_world", name="lattice_world", namespace="telecube",
             parameters=[params], output="screen"),
        Node(package=PACKAGE, executable="module_swarm", name="swarm", namespace="telecube",
             parameters=[params], output="screen"),
        Node(package=PACKAGE, executable="gp_node", name="gp_node", namespace="telecube",
             parameters=[params], output="screen"),
    ])
