"""A participant without SROS2 credentials, in real rclpy (Jazzy), for
tests/dds/security.rs: on a domain where the suite runs secured, it looks at
the graph, listens to the world, publishes decisions and asks to set and
list the world's parameters for SECONDS seconds, then writes what it got as
JSON to OUT: the suite's topics and nodes it saw, the samples it received,
whether the world's parameter services answered.

usage: rclpy_intruder.py NAMESPACE SECONDS OUT_JSON
"""
import json
import sys
import time
from pathlib import Path

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import ListParameters, SetParameters
from telecube_msgs.msg import ModuleDecisions, WorldBodies, WorldState


def main():
    ns, seconds, out = sys.argv[1], float(sys.argv[2]), Path(sys.argv[3])
    rclpy.init()
    node = rclpy.create_node("intruder")
    got = {"bodies": 0, "states": 0}

    def count(key):
        def on(_msg):
            got[key] += 1
        return on

    node.create_subscription(WorldBodies, f"{ns}/world/bodies", count("bodies"), 10)
    node.create_subscription(WorldState, f"{ns}/world/state", count("states"), 10)
    decisions = node.create_publisher(ModuleDecisions, f"{ns}/swarm/decisions", 10)
    lister = node.create_client(ListParameters, f"{ns}/lattice_world/list_parameters")
    setter = node.create_client(SetParameters, f"{ns}/lattice_world/set_parameters")
    end = time.monotonic() + seconds
    answered = {"list": False, "set": False}
    while time.monotonic() < end:
        decisions.publish(ModuleDecisions())
        for key, client, request in (
            ("list", lister, ListParameters.Request()),
            ("set", setter, SetParameters.Request(parameters=[Parameter(
                name="tick_rate", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=1.0))])),
        ):
            if client.service_is_ready():
                future = client.call_async(request)
                rclpy.spin_until_future_complete(node, future, timeout_sec=1.0)
                answered[key] = answered[key] or future.done()
        rclpy.spin_once(node, timeout_sec=0.1)
    got["answered"] = answered
    got["topics"] = sorted(n for n, _ in node.get_topic_names_and_types() if n.startswith(ns))
    got["nodes"] = sorted(f"{n_ns.rstrip('/')}/{n}" for n, n_ns in node.get_node_names_and_namespaces())
    got["decision_subscribers"] = node.count_subscribers(f"{ns}/swarm/decisions")
    out.write_text(json.dumps(got))
    node.destroy_node()
    rclpy.shutdown()
    print(json.dumps(got))


if __name__ == "__main__":
    main()
