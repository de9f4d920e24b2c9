"""What `ros2 param describe` shows for every parameter of some nodes, for
tests/dds/params.rs: a real rclpy (Jazzy) node calls each node's
rcl_interfaces/ListParameters and DescribeParameters services.

usage: rclpy_describe.py NODE [NODE...] OUT_JSON   (NODE: /telecube/swarm)
"""
import json
import sys
import time
from pathlib import Path

import rclpy
from rcl_interfaces.srv import DescribeParameters, ListParameters


def main():
    nodes, out = sys.argv[1:-1], Path(sys.argv[-1])
    rclpy.init()
    node = rclpy.create_node("describer")

    def call(client, request, timeout=20.0):
        end = time.monotonic() + timeout
        while not client.service_is_ready() and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
        future = client.call_async(request)
        while not future.done() and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        return future.result()

    got = {}
    for target in nodes:
        listed = call(node.create_client(ListParameters, f"{target}/list_parameters"), ListParameters.Request())
        names = [] if listed is None else list(listed.result.names)
        described = call(node.create_client(DescribeParameters, f"{target}/describe_parameters"),
                         DescribeParameters.Request(names=names))
        got[target] = {} if described is None else {
            d.name: {
                "type": d.type,
                "description": d.description,
                "additional_constraints": d.additional_constraints,
                "read_only": d.read_only,
                "integer_range": [[r.from_value, r.to_value] for r in d.integer_range],
                "floating_point_range": [[r.from_value, r.to_value] for r in d.floating_point_range],
            }
            for d in described.descriptors
        }
    out.write_text(json.dumps(got))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
