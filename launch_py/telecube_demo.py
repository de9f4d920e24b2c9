"""What the tunnel, filter and sort launch files share: the world, the swarm and
the GP node of one task, each reading params/nodes/<task>.yaml from the
installed share directory of telecube_nodes (or the file `params_file` names),
with the launch arguments a user reaches for.

Not a launch file itself: installed beside the package's launch folder, in
share/telecube_nodes/launch_lib/, so `ros2 launch` offers only launch files.

An argument left empty leaves the params file's value; one given is passed to
the nodes it concerns, typed as YAML would type it (true, 5, 20.0, text):

    ros2 launch telecube_nodes tunnel.launch.py --show-args
    ros2 launch telecube_nodes tunnel.launch.py generations:=5 tick_rate:=50.0 record:=run.mcap
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = "telecube_nodes"
WORLD, SWARM, GP = "lattice_world", "swarm", "gp_node"

# (argument, default, description, the nodes it sets a parameter of)
ARGUMENTS = [
    ("namespace", "telecube", "namespace of every node and topic", ()),
    ("params_file", "", "params YAML of all three nodes; empty: share/telecube_nodes/params/nodes/<task>.yaml", ()),
    ("seed", "", "seed of the GP run and of the world's episodes; empty: the params file's", (WORLD, GP)),
    ("generations", "", "GP generations; empty: the params file's", (GP,)),
    ("population", "", "GP population size; empty: the params file's", (GP,)),
    ("tick_rate", "", "world ticks per second (0: as fast as the swarm answers); empty: the params file's", (WORLD,)),
    ("follow_winners", "", "true: the swarm deploys each new GP winner; empty: the params file's", (SWARM,)),
    ("use_sim_time", "", "true: every node runs on the world's /clock; empty: wall time", (WORLD, SWARM, GP)),
    ("record", "", "a file to record the run to (rosbag2 MCAP: Foxglove, ros2 bag play); empty: none", (WORLD,)),
    ("overwrite", "", "true: replace an existing record file (else the world refuses to start); empty: the params file's", (WORLD,)),
    ("foxglove_port", "", "a port for the world's Foxglove WebSocket server (Foxglove, Lichtblick: ws://localhost:PORT); empty: the params file's (none)", (WORLD,)),
    ("enclaves", "", "SROS2: each node runs with --enclave ENCLAVES/<node> (e.g. /telecube, as nodes/keystore.sh makes them; export ROS_SECURITY_ENABLE=true and ROS_SECURITY_KEYSTORE); empty: no enclave", ()),
]


def typed(text):
    """A launch argument as a parameter value, as YAML types it (and rcl: a
    number with `_` in it, which Python's int() would take, is text)."""
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    if "_" in text:
        return text
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def nodes(context, task):
    given = {name: LaunchConfiguration(name).perform(context) for name, *_ in ARGUMENTS}
    for name, value in given.items():
        # A newline or another control character would reach a file or topic name.
        if any(ord(c) < 32 or ord(c) == 127 for c in value):
            raise RuntimeError(f"launch argument {name}: control characters (a newline ...) are not allowed")
    params = given["params_file"] or os.path.join(
        get_package_share_directory(PACKAGE), "params", "nodes", f"{task}.yaml")
    overrides = {WORLD: {}, SWARM: {}, GP: {}}
    for name, _, _, targets in ARGUMENTS:
        for node in targets:
            if given[name] != "":
                overrides[node][name] = typed(given[name])
    def secured(node):
        enclaves = given["enclaves"].rstrip("/")
        return {"ros_arguments": ["--enclave", f"{enclaves}/{node}"]} if enclaves else {}

    return [
        Node(package=PACKAGE, executable=exe, name=node, namespace=given["namespace"],
             parameters=[params] + ([overrides[node]] if overrides[node] else []), output="screen",
             **secured(node))
        for exe, node in [("lattice_world", WORLD), ("module_swarm", SWARM), ("gp_node", GP)]
    ]


def demo(task):
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=description)
         for name, default, description, _ in ARGUMENTS]
        + [OpaqueFunction(function=nodes, args=[task])])
