"""What a ROS 2 user does with `ros2 param`, done with real rclpy (Jazzy), for
tests/dds/ros_user.rs.

usage: rclpy_user.py dump NODE [NODE...] DIR OUT_JSON
    `ros2 param dump NODE > DIR/<name>.yaml` for each node, as ros2param's
    dump verb writes it: `{/ns/node: {ros__parameters: {...}}}` from
    ListParameters and GetParameters, names split at `.` into nested maps,
    yaml.dump(default_flow_style=False). OUT_JSON: {node: {name: value}}.

usage: rclpy_user.py latched WORLD STEPS OUT_JSON
    A viewer that joins a paused world (as `ros2 topic echo --once`, RViz
    or Foxglove would, transient local as the writers offer): the tick of
    the world state and markers it gets within 10 s; with STEPS > 0 it then
    steps the world STEPS ticks (telecube_msgs/Step) and a second viewer
    joins. OUT_JSON: {"first": {state, markers}, "after_step": {...}}.

usage: rclpy_user.py reset WORLD TASK_FILE SECONDS OUT_JSON
    `ros2 service call WORLD/reset telecube_msgs/srv/Reset` to TASK_FILE,
    then `ros2 topic hz .../world/cost` for SECONDS after a 5 s settle (the
    first tick after a reset may wait wait_for_swarm, and modules nobody runs
    get the full deadline once more before the world stops waiting for them).
    OUT_JSON: {"reset": {success, message}, "ticks_per_second": rate}.

usage: rclpy_user.py mistype NODE NAME VALUE_JSON OUT_JSON
    `ros2 param set NODE NAME VALUE` with a value of another type, while
    following /rosout. OUT_JSON: {"result": {successful, reason}, "rosout":
    [{name, level, msg}, ...] (what the node logged within a few seconds)}.
"""
import json
import sys
import time
from pathlib import Path

import rclpy
import yaml
from rcl_interfaces.msg import Log, Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


def value_of(v):
    """ros2param's get_value: the Python value of a ParameterValue."""
    return {
        ParameterType.PARAMETER_BOOL: lambda: v.bool_value,
        ParameterType.PARAMETER_INTEGER: lambda: v.integer_value,
        ParameterType.PARAMETER_DOUBLE: lambda: v.double_value,
        ParameterType.PARAMETER_STRING: lambda: v.string_value,
        ParameterType.PARAMETER_BYTE_ARRAY: lambda: list(v.byte_array_value),
        ParameterType.PARAMETER_BOOL_ARRAY: lambda: list(v.bool_array_value),
        ParameterType.PARAMETER_INTEGER_ARRAY: lambda: list(v.integer_array_value),
        ParameterType.PARAMETER_DOUBLE_ARRAY: lambda: list(v.double_array_value),
        ParameterType.PARAMETER_STRING_ARRAY: lambda: list(v.string_array_value),
    }.get(v.type, lambda: None)()


def insert(tree, name, value):
    """ros2param's insert_dict: `a.b` goes to tree[a][b]."""
    head, dot, rest = name.partition(".")
    if dot:
        insert(tree.setdefault(head, {}), rest, value)
    else:
        tree[name] = value


class User:
    def __init__(self):
        rclpy.init()
        self.node = rclpy.create_node("ros2_user")

    def call(self, srv, name, request, timeout=20.0):
        client = self.node.create_client(srv, name)
        end = time.monotonic() + timeout
        while not client.service_is_ready() and time.monotonic() < end:
            rclpy.spin_once(self.node, timeout_sec=0.1)
        future = client.call_async(request)
        while not future.done() and time.monotonic() < end:
            rclpy.spin_once(self.node, timeout_sec=0.05)
        if not future.done():
            raise SystemExit(f"{name}: no answer in {timeout} s")
        return future.result()

    def dump(self, target):
        names = sorted(self.call(ListParameters, f"{target}/list_parameters", ListParameters.Request()).result.names)
        got = self.call(GetParameters, f"{target}/get_parameters", GetParameters.Request(names=names))
        values = {n: value_of(v) for n, v in zip(names, got.values)}
        tree = {}
        for n, v in values.items():
            insert(tree, n, v)
        return values, yaml.dump({target: {"ros__parameters": tree}}, default_flow_style=False)

    def mistype(self, target, name, value):
        records = []
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
        self.node.create_subscription(Log, "/rosout", lambda m: records.append(
            {"name": m.name, "level": int.from_bytes(m.level, "little") if isinstance(m.level, bytes) else m.level,
             "msg": m.msg}), qos)
        # Matched with the node's /rosout writer before the set, so its line is not missed.
        end = time.monotonic() + 10.0
        while self.node.count_publishers("/rosout") < 2 and time.monotonic() < end:
            rclpy.spin_once(self.node, timeout_sec=0.1)
        for _ in range(10):
            rclpy.spin_once(self.node, timeout_sec=0.1)
        pv = ParameterValue()
        if isinstance(value, bool):
            pv.type, pv.bool_value = ParameterType.PARAMETER_BOOL, value
        elif isinstance(value, int):
            pv.type, pv.integer_value = ParameterType.PARAMETER_INTEGER, value
        elif isinstance(value, float):
            pv.type, pv.double_value = ParameterType.PARAMETER_DOUBLE, value
        else:
            pv.type, pv.string_value = ParameterType.PARAMETER_STRING, str(value)
        answer = self.call(SetParameters, f"{target}/set_parameters",
                           SetParameters.Request(parameters=[Parameter(name=name, value=pv)]))
        result = answer.results[0]
        end = time.monotonic() + 5.0
        while time.monotonic() < end and not any(name in r["msg"] for r in records):
            rclpy.spin_once(self.node, timeout_sec=0.1)
        return {"result": {"successful": result.successful, "reason": result.reason}, "rosout": records}


def view(world, seconds=10.0):
    """A viewer node of its own (one that joins now): the state's tick and
    the markers' count, or None for what did not come."""
    from telecube_msgs.msg import WorldState
    from visualization_msgs.msg import MarkerArray

    ns = world.rsplit("/", 1)[0]
    node = rclpy.create_node("late_viewer")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    got = {"state": None, "markers": None}
    node.create_subscription(WorldState, f"{ns}/world/state", lambda m: got.update(state=int(m.tick)), latched)
    node.create_subscription(MarkerArray, f"{ns}/world/markers", lambda m: got.update(markers=len(m.markers)), latched)
    end = time.monotonic() + seconds
    while time.monotonic() < end and None in got.values():
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    return got


def main():
    mode, args = sys.argv[1], sys.argv[2:]
    user = User()
    if mode == "dump":
        *targets, folder, out = args
        got = {}
        for target in targets:
            values, text = user.dump(target)
            got[target] = values
            Path(folder, target.strip("/").replace("/", "_") + ".yaml").write_text(text)
        Path(out).write_text(json.dumps(got))
    elif mode == "latched":
        from telecube_msgs.srv import Step

        world, steps, out = args
        got = {"first": view(world)}
        if int(steps) > 0:
            answer = user.call(Step, f"{world}/step", Step.Request(ticks=int(steps)))
            got["stepped_to"] = int(answer.tick)
            got["after_step"] = view(world)
        Path(out).write_text(json.dumps(got))
    elif mode == "reset":
        from std_msgs.msg import Float64
        from telecube_msgs.srv import Reset

        world, task_file, seconds, out = args
        ns = world.rsplit("/", 1)[0]
        stamps = []
        user.node.create_subscription(Float64, f"{ns}/world/cost", lambda m: stamps.append(time.monotonic()), 100)
        answer = user.call(Reset, f"{world}/reset", Reset.Request(task_file=task_file, seed=1))
        start = time.monotonic() + 5.0
        end = start + float(seconds)
        while time.monotonic() < end:
            rclpy.spin_once(user.node, timeout_sec=0.05)
        counted = [t for t in stamps if t >= start]
        Path(out).write_text(json.dumps({"reset": {"success": answer.success, "message": answer.message},
                                         "ticks_per_second": len(counted) / float(seconds)}))
    elif mode == "mistype":
        target, name, value, out = args
        Path(out).write_text(json.dumps(user.mistype(target, name, json.loads(value))))
    else:
        raise SystemExit(f"unknown mode {mode}")
    user.node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
