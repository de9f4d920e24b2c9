"""A real rclpy (Jazzy) node that listens to gp_node, for tests/dds/gp_node.rs.

usage: rclpy_gp_listener.py NAMESPACE TIMEOUT_S [DEPTH SETTLE_S] OUT_JSON

Subscribes to NAMESPACE/gp/winner with transient-local QoS, keep-last DEPTH
(default 1; so it must receive the last winner even though it joins after
gp_node published it) and to NAMESPACE/gp/stats with rclpy's default QoS
(each generation's number, and its best, mean, median and worst cost);
writes what it got as JSON and exits once a winner with a validation cost has
arrived and SETTLE_S more seconds have passed (default 0: at once), or at the
timeout. A late listener with a deep history and a settle time shows whether
any older winner is handed over too. It also says how many publishers the
winner topic has at the end (`ros2 topic info`).
"""
import json
import math
import sys
import time
from pathlib import Path

import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from telecube_msgs.msg import GpStats, Winner


def main():
    ns, timeout, out = sys.argv[1], float(sys.argv[2]), Path(sys.argv[-1])
    depth, settle = (int(sys.argv[3]), float(sys.argv[4])) if len(sys.argv) == 6 else (1, 0.0)
    rclpy.init()
    node = rclpy.create_node("gp_listener")
    got = {"winners": [], "stats": [], "costs": [], "nodes": []}
    latched = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
    node.create_subscription(Winner, f"{ns}/gp/winner", lambda m: got["winners"].append(
        {"program": m.program, "cost": m.cost, "validation_cost": None if math.isnan(m.validation_cost) else m.validation_cost,
         "generation": m.generation, "primitive_set": m.primitive_set, "task": m.task, "seed": m.seed}), latched)
    def on_stats(m):
        got["stats"].append(m.generation)
        got["costs"].append([m.generation, m.best, m.mean, m.median, m.worst])

    node.create_subscription(GpStats, f"{ns}/gp/stats", on_stats, 10)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
        if any(w["validation_cost"] is not None for w in got["winners"]):
            deadline = min(deadline, time.monotonic() + settle)
            if settle == 0.0:
                break
    # The graph as `ros2 topic info` shows it: one winner publisher for the run.
    got["winner_publishers"] = node.count_publishers(f"{ns}/gp/winner")
    got["nodes"] = sorted(f"{n_ns.rstrip('/')}/{n}" for n, n_ns in node.get_node_names_and_namespaces())
    out.write_text(json.dumps(got))
    node.destroy_node()
    rclpy.shutdown()
    print(f"winners {len(got['winners'])} stats {len(got['stats'])}")


if __name__ == "__main__":
    main()
