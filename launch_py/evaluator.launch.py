"""One evaluator: fitness evaluation as a ROS 2 action, on every core of this
machine, for every gp_node and `telecube evolve --evaluators` on the domain.

Start it on each machine that should help a GP run (same ROS_DOMAIN_ID); the
next generation uses it. Its node name is unique (evaluator_<host>_<pid>), so
the launch file gives none. Every parameter is in params/nodes/evaluator.yaml.

    ros2 launch telecube_nodes evaluator.launch.py                # after colcon build (or nodes/install-ament.sh)
    ros2 launch telecube_nodes evaluator.launch.py threads:=4
    ros2 launch telecube_nodes evaluator.launch.py task:=params/tasks/sort.yaml primitives:=params/primitives/all.yaml
"""
import os
import sys

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

# The launch files' shared part: beside them in the repository, in
# share/telecube_nodes/launch_lib/ when installed (only launch files in launch/).
here = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [here, os.path.join(here, "..", "launch_lib")]
from telecube_demo import PACKAGE, typed  # noqa: E402

# (argument, default, description); all but namespace and params_file are parameters.
ARGUMENTS = [
    ("namespace", "telecube", "namespace the evaluator serves in (where GP nodes look for evaluators)"),
    ("params_file", "", "the evaluator's params YAML; empty: share/telecube_nodes/params/nodes/evaluator.yaml"),
    ("threads", "", "threads to evaluate on (0: every core); empty: the params file's"),
    ("task", "", "a task file to serve only (with primitives); empty: the params file's (any task)"),
    ("primitives", "", "a primitive set to serve only (with task); empty: the params file's (any set)"),
]


def evaluator(context):
    given = {name: LaunchConfiguration(name).perform(context) for name, *_ in ARGUMENTS}
    params = given["params_file"] or os.path.join(
        get_package_share_directory(PACKAGE), "params", "nodes", "evaluator.yaml")
    overrides = {name: typed(given[name]) for name in ("threads", "task", "primitives") if given[name] != ""}
    return [Node(package=PACKAGE, executable="evaluator", namespace=given["namespace"],
                 parameters=[params] + ([overrides] if overrides else []), output="screen")]


def generate_launch_description():
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=description)
         for name, default, description in ARGUMENTS]
        + [OpaqueFunction(function=evaluator)])
