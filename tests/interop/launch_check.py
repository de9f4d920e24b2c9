"""Reads a Python launch file the way `ros2 launch` would and prints the command
line of every node it describes, for tests/dds/launch.rs.

usage: launch_check.py LAUNCH_FILE [NAME:=VALUE ...]
usage: launch_check.py LAUNCH_FILE --show-args

launch and launch_ros are not on PyPI, so this script stands in for them with
the classes the launch files use (LaunchDescription, DeclareLaunchArgument,
OpaqueFunction, LaunchConfiguration, Node), recording what they are given;
ament_index_python (real, from PyPI) resolves the package's share directory and
executables from AMENT_PREFIX_PATH exactly as in a ROS 2 install. For each Node
it prints one JSON line: the executable's path as launch_ros resolves it
(<prefix>/lib/<package>/<executable>) and the arguments launch_ros passes
(--ros-args -r __node:=NAME -r __ns:=/NS --params-file FILE -p NAME:=VALUE ...).
With --show-args it prints the declared arguments instead, one JSON line each.

It fails (exit 1, the reason on stderr) where `ros2 launch` would, and where a
launch file is wrong without `ros2 launch` noticing: no
generate_launch_description(); an argument given that is not declared (ros2
launch ignores it silently); a declared argument the file never reads; a node
whose executable is not in the install.
"""
import importlib.util
import json
import os
import sys
import types

from ament_index_python.packages import get_package_prefix


def fail(reason):
    print(f"launch_check: {reason}", file=sys.stderr)
    sys.exit(1)


class LaunchDescription:
    def __init__(self, entities):
        self.entities = list(entities)


class DeclareLaunchArgument:
    def __init__(self, name, *, default_value=None, description=""):
        self.name, self.default_value, self.description = name, default_value, description


class OpaqueFunction:
    def __init__(self, *, function, args=(), kwargs=None):
        self.function, self.args, self.kwargs = function, list(args), dict(kwargs or {})


class Context:
    def __init__(self, configurations):
        self.launch_configurations = configurations
        self.read = set()


class LaunchConfiguration:
    def __init__(self, name):
        self.name = name

    def perform(self, context):
        if self.name not in context.launch_configurations:
            fail(f"launch configuration '{self.name}' does not exist")
        context.read.add(self.name)
        return context.launch_configurations[self.name]


def value_text(v):
    return ("true" if v else "false") if isinstance(v, bool) else str(v)


class Node:
    def __init__(self, *, package, executable, name=None, namespace=None, parameters=(), arguments=(),
                 remappings=(), ros_arguments=(), output=None):
        self.package, self.executable, self.name, self.namespace = package, executable, name, namespace
        self.parameters, self.arguments, self.remappings = list(parameters), list(arguments), list(remappings)
        self.ros_arguments = list(ros_arguments)

    def command(self):
        exe = f"{get_package_prefix(self.package)}/lib/{self.package}/{self.executable}"
        if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
            fail(f"node {self.name}: executable {exe} is not in the install")
        # launch_ros puts ros_arguments right after --ros-args.
        args = list(self.arguments) + ["--ros-args"] + self.ros_arguments
        if self.name:
            args += ["-r", f"__node:={self.name}"]
        if self.namespace:
            args += ["-r", f"__ns:=/{self.namespace.lstrip('/')}"]
        for p in self.parameters:
            if isinstance(p, dict):
                args += [a for k, v in p.items() for a in ("-p", f"{k}:={value_text(v)}")]
            else:
                args += ["--params-file", str(p)]
        for a, b in self.remappings:
            args += ["-r", f"{a}:={b}"]
        return {"package": self.package, "executable": exe, "name": self.name, "args": args}


launch = types.ModuleType("launch")
launch.LaunchDescription = LaunchDescription
launch.actions = types.ModuleType("launch.actions")
launch.actions.DeclareLaunchArgument = DeclareLaunchArgument
launch.actions.OpaqueFunction = OpaqueFunction
launch.substitutions = types.ModuleType("launch.substitutions")
launch.substitutions.LaunchConfiguration = LaunchConfiguration
launch_ros = types.ModuleType("launch_ros")
launch_ros.actions = types.ModuleType("launch_ros.actions")
launch_ros.actions.Node = Node
sys.modules.update({"launch": launch, "launch.actions": launch.actions, "launch.substitutions": launch.substitutions,
                    "launch_ros": launch_ros, "launch_ros.actions": launch_ros.actions})


def main():
    path, rest = sys.argv[1], sys.argv[2:]
    spec = importlib.util.spec_from_file_location("launch_file", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if not callable(getattr(module, "generate_launch_description", None)):
        fail(f"{path} does not contain the required function 'generate_launch_description()'")
    entities = module.generate_launch_description().entities
    declared = {e.name: e for e in entities if isinstance(e, DeclareLaunchArgument)}
    if rest == ["--show-args"]:
        for a in declared.values():
            print(json.dumps({"name": a.name, "default": a.default_value, "description": a.description}))
        return
    given = dict(r.split(":=", 1) for r in rest)
    if unknown := sorted(set(given) - set(declared)):
        fail(f"arguments not declared by {path}: {', '.join(unknown)}")
    context = Context({name: given.get(name, a.default_value) for name, a in declared.items()})
    nodes = []
    for e in entities:
        if isinstance(e, OpaqueFunction):
            nodes += [n for n in e.function(context, *e.args, **e.kwargs) or [] if isinstance(n, Node)]
        elif isinstance(e, Node):
            nodes.append(e)
    if unread := sorted(set(declared) - context.read):
        fail(f"arguments declared by {path} but never used: {', '.join(unread)}")
    for n in nodes:
        print(json.dumps(n.command()))


if __name__ == "__main__":
    main()
