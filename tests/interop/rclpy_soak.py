"""The operator and the attacker of the soak test (tests/dds/soak.rs), real
Jazzy rclpy.

usage: rclpy_soak.py NAMESPACE SWARMS SECONDS FLOOD_AT OUT_JSON

For SECONDS: every 3 s sets `program` on each swarm node named in SWARMS
(comma-separated node names under NAMESPACE), cycling through three programs;
at FLOOD_AT seconds, answers the world's current tick with 20,000 samples of
malformed decisions. Writes when each swap and the flood happened (Unix seconds) and
whether each swap was accepted.
"""
import json
import sys
import time
from pathlib import Path

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from telecube_msgs.msg import ModuleDecision, ModuleDecisions, WorldBodies

PROGRAMS = ["(Move 0.5)", "(If (ReadSensorShouldPass 0.0) (Move 0.2) (Move 0.8))", "0.0"]


def main():
    ns, swarms, seconds, flood_at, out = sys.argv[1], sys.argv[2].split(","), float(sys.argv[3]), float(sys.argv[4]), Path(sys.argv[5])
    rclpy.init()
    node = rclpy.create_node("soak_operator")
    setters = [node.create_client(SetParameters, f"{ns}/{s}/set_parameters") for s in swarms]
    decisions = node.create_publisher(ModuleDecisions, f"{ns}/swarm/decisions", 1000)
    latest = {}
    node.create_subscription(WorldBodies, f"{ns}/world/bodies", lambda b: latest.update(view=(b.episode, b.tick)), 10)
    swaps, flood = [], None
    start = time.monotonic()
    next_swap = start + 3.0
    pending = []
    k = 0
    while time.monotonic() < start + seconds:
        rclpy.spin_once(node, timeout_sec=0.05)
        now = time.monotonic()
        if now >= next_swap:
            next_swap += 3.0
            value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=PROGRAMS[k % len(PROGRAMS)])
            k += 1
            for s in setters:
                if s.service_is_ready():
                    pending.append((time.time(), s.call_async(SetParameters.Request(parameters=[Parameter(name="program", value=value)]))))
        if flood is None and now >= start + flood_at and latest:
            episode, tick = latest["view"]
            began = time.time()
            bad = ModuleDecisions(decisions=[ModuleDecision(episode=episode, tick=tick, module_id=0, moved_dir=9,
                                                            pushed_object=-1, registers=[0.0] * 4)])
            for _ in range(20_000):
                decisions.publish(bad)
            flood = {"began": began, "ended": time.time(), "sent": 20_000}
        for at, f in list(pending):
            if f.done():
                pending.remove((at, f))
                r = f.result()
                swaps.append({"at": at, "accepted": bool(r and r.results[0].successful)})
    out.write_text(json.dumps({"swaps": swaps, "flood": flood}))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
