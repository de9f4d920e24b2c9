"""What the tunnel, filter and sort launch files share: the world, the swarm and
the GP node of one task, each reading params/nodes/<task>.yaml from the
installed share directory of telecube_nodes."""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch_ros.actions import Node

PACKAGE = "telecube_nodes"


def demo(task):
    params = os.path.join(get_package_share_directory(PACKAGE), "params", "nodes", f"{task}.yaml")
    return LaunchDescription([
        Node(package=PACKAGE, executable="lattice_world", name="lattice_world", namespace="telecube",
             parameters=[params], output="screen"),
        Node(package=PACKAGE, executable="module_swarm", name="swarm", namespace="telecube",
             parameters=[params], output="screen"),
        Node(package=PACKAGE, executable="gp_node", name="gp_node", namespace="telecube",
             parameters=[params], output="screen"),
    ])
