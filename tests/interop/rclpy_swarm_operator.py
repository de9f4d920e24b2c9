"""A real rclpy (Jazzy) node operating a running swarm, for tests/dds/swarm.rs.

usage: rclpy_swarm_operator.py NAMESPACE MODULE OUT_JSON

What a researcher at a ROS 2 console would do: echo one module's state topic
(NAMESPACE/mNNN/state), then set the swarm's `program` parameter through its
rcl_interfaces/SetParameters service (what `ros2 param set` calls): first a
program that does not parse (it must be refused with the parse error), then
"(Move 0.8)" (it must be accepted, and the module must start moving). Then
what the parameters read back after each kind of swap: `program` (canonical
text), `program_file` and `program_source`, at the start, after a program by
parameter (written with a comment and extra spaces), after a program file,
and after a winner published on NAMESPACE/gp/winner with follow_winners set.
Writes what happened as JSON.
"""
import json
import sys
import time
from pathlib import Path

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from telecube_msgs.msg import ModuleState, Winner


def main():
    ns, module, out = sys.argv[1], int(sys.argv[2]), Path(sys.argv[3])
    rclpy.init()
    node = rclpy.create_node("swarm_operator")
    states = []
    node.create_subscription(ModuleState, f"{ns}/m{module:03d}/state",
                             lambda m: states.append({"tick": m.tick, "id": m.id, "cell": [int(c) for c in m.cell]}), 10)
    got = {"before": [], "after": [], "refused": None, "accepted": None, "program": None, "startup_only": None}

    def spin_for(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)

    def call(client, request, timeout=10.0):
        future = client.call_async(request)
        end = time.monotonic() + timeout
        while not future.done() and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        return future.result()

    def set_parameter(name, value):
        req = SetParameters.Request()
        req.parameters = [Parameter(name=name, value=value)]
        res = call(setter, req)
        return None if res is None else {"successful": res.results[0].successful, "reason": res.results[0].reason}

    def set_program(text):
        return set_parameter("program", ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=text))

    setter = node.create_client(SetParameters, f"{ns}/swarm/set_parameters")
    getter = node.create_client(GetParameters, f"{ns}/swarm/get_parameters")
    end = time.monotonic() + 20
    while not (setter.service_is_ready() and len(states) >= 5) and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    got["before"] = states[-5:]

    def read_back():
        names = ["program", "program_file", "program_source"]
        res = call(getter, GetParameters.Request(names=names))
        return None if res is None else {n: v.string_value for n, v in zip(names, res.values)}

    got["read_back"] = {"start": read_back()}
    got["refused"] = set_program("(Move 0.8")
    got["accepted"] = set_program("(Move 0.8)")
    got["startup_only"] = set_parameter(
        "wait_timeout", ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=9.0))
    res = call(getter, GetParameters.Request(names=["program"]))
    got["program"] = None if res is None else res.values[0].string_value
    states.clear()
    spin_for(3.0)
    got["after"] = states[-20:]

    def string(text):
        return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=text)

    def read_back_when(done, seconds=8.0):
        """The read-back once `done` holds of it (or what it is after `seconds`)."""
        end = time.monotonic() + seconds
        r = read_back()
        while not (r and done(r)) and time.monotonic() < end:
            spin_for(0.1)
            r = read_back()
        return r

    set_program("(Move   0.5)  ; slower")
    got["read_back"]["parameter"] = read_back_when(lambda r: r["program"] == "(Move 0.5)")
    set_parameter("program_file", string("params/programs/nothing.sexp"))
    got["read_back"]["file"] = read_back_when(lambda r: r["program_source"].startswith("program_file"))
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    winners = node.create_publisher(Winner, f"{ns}/gp/winner", latched)
    winners.publish(Winner(program="(Move 0.25)", cost=1.5, generation=29))
    set_parameter("follow_winners", ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=True))
    got["read_back"]["winner"] = read_back_when(lambda r: r["program_source"].startswith("winner"))
    got["read_only"] = set_parameter("program_source", string("made up"))
    out.write_text(json.dumps(got))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
