"""A real rclpy (Jazzy) node naming files our nodes must not read, or not
repeat, for tests/dds/refusals.rs.

usage: rclpy_files.py NAMESPACE PATH... OUT_JSON

For each PATH: sets the swarm's `program_file` to it (rcl_interfaces
SetParameters, what `ros2 param set` calls) and calls the world's `~/reset`
with it as `task_file`. Writes each answer (success, reason or message) and
how long it took, as JSON keyed by path.
"""
import json
import sys
import time
from pathlib import Path

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from telecube_msgs.srv import Reset


def main():
    ns, paths, out = sys.argv[1], sys.argv[2:-1], Path(sys.argv[-1])
    rclpy.init()
    node = rclpy.create_node("file_namer")
    setter = node.create_client(SetParameters, f"{ns}/swarm/set_parameters")
    reset = node.create_client(Reset, f"{ns}/lattice_world/reset")
    end = time.monotonic() + 20
    while not (setter.service_is_ready() and reset.service_is_ready()) and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)

    def call(client, request, timeout=10.0):
        started = time.monotonic()
        future = client.call_async(request)
        while not future.done() and time.monotonic() < started + timeout:
            rclpy.spin_once(node, timeout_sec=0.02)
        return future.result(), time.monotonic() - started

    # An empty SetParameters first: the first request right after discovery
    # can wait a heartbeat for reliable delivery (3 s seen on a loaded CI
    # machine), which is DDS matching, not the file check the times measure.
    call(setter, SetParameters.Request(parameters=[]))
    got = {}
    for path in paths:
        value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=path)
        res, took = call(setter, SetParameters.Request(parameters=[Parameter(name="program_file", value=value)]))
        program = None if res is None else {"successful": res.results[0].successful,
                                            "reason": res.results[0].reason, "seconds": took}
        res, took = call(reset, Reset.Request(task_file=path, seed=1))
        task = None if res is None else {"successful": res.success, "reason": res.message, "seconds": took}
        got[path] = {"program_file": program, "task_file": task}
    out.write_text(json.dumps(got))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
