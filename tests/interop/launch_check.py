"""Reads a Python launch file the way `ros2 launch` would and prints the command
line of every node it describes, for tests/dds/launch.rs.

usage: launch_check.py LAUNCH_FILE

launch and launch_ros are not on PyPI, so this script stands in for them with
the two classes the launch files use, recording what they are given;
ament_index_python (real, from PyPI) resolves the package's share directory and
executables from AMENT_PREFIX_PATH exactly as in a ROS 2 install. For each Node
it prints one JSON line: the executable's path as launch_ros resolves it
(<prefix>/lib/<package>/<executable>) and the arguments launch_ros passes
(--ros-args -r __node:=NAME -r __ns:=/NS --params-file FILE ...).
"""
import importlib.util
import json
import sys
import types

from ament_index_python.packages import get_package_prefix


class LaunchDescription:
    def __init__(self, entities):
        self.entities = list(entities)


class Node:
    def __init__(self, *, package, executable, name=None, namespace=None, parameters=(), arguments=(),
                 remappings=(), output=None):
        self.package, self.executable, self.name, self.namespace = package, executable, name, namespace
        self.parameters, self.arguments, self.remappings = list(parameters), list(arguments), list(remappings)

    def command(self):
        exe = f"{get_package_prefix(self.package)}/lib/{self.package}/{self.executable}"
        args = list(self.arguments) + ["--ros-args"]
        if self.name:
            args += ["-r", f"__node:={self.name}"]
        if self.namespace:
            args += ["-r", f"__ns:=/{self.namespace.lstrip('/')}"]
        for p in self.parameters:
            if isinstance(p, dict):
                args += [a for k, v in p.items() for a in ("-p", f"{k}:={v}")]
            else:
                args += ["--params-file", str(p)]
        for a, b in self.remappings:
            args += ["-r", f"{a}:={b}"]
        return {"package": self.package, "executable": exe, "name": self.name, "args": args}


launch = types.ModuleType("launch")
launch.LaunchDescription = LaunchDescription
launch_ros = types.ModuleType("launch_ros")
launch_ros.actions = types.ModuleType("launch_ros.actions")
launch_ros.actions.Node = Node
sys.modules.update({"launch": launch, "launch_ros": launch_ros, "launch_ros.actions": launch_ros.actions})

spec = importlib.util.spec_from_file_location("launch_file", sys.argv[1])
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
for entity in module.generate_launch_description().entities:
    print(json.dumps(entity.command()))
