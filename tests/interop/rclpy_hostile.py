"""A real rclpy (Jazzy) node sending what our nodes must refuse, for tests/dds/refusals.rs.

usage: rclpy_hostile.py NAMESPACE OUT_JSON

1. Publishes a winner whose program does not parse on NAMESPACE/gp/winner
   (reliable, transient-local, as gp_node does), for a swarm that follows winners.
2. Waits for the world's first tick on NAMESPACE/world/bodies (its bodies and
   views) and answers it with malformed decisions for module 0 (face 9 does
   not exist), five samples of ModuleDecisions, for that very episode and tick,
   so the world reads (and refuses) them.
"""
import json
import sys
import time
from pathlib import Path

import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from telecube_msgs.msg import ModuleDecision, ModuleDecisions, Winner, WorldBodies


def main():
    ns, out = sys.argv[1], Path(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("hostile")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
    winners = node.create_publisher(Winner, f"{ns}/gp/winner", latched)
    decisions = node.create_publisher(ModuleDecisions, f"{ns}/swarm/decisions", 100)
    views = []
    node.create_subscription(WorldBodies, f"{ns}/world/bodies", lambda b: views.append((b.episode, b.tick)), 100)
    # The swarm's reader must match first: a sample sent before is kept, but only while we live.
    end = time.monotonic() + 15
    while winners.get_subscription_count() == 0 and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    winners.publish(Winner(program="(Move 0.8", cost=1.0, validation_cost=1.0, generation=7,
                           primitive_set="all", task="tunnel", seed=1))
    end = time.monotonic() + 20
    while not views and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    sent = 0
    if views:
        episode, tick = views[-1]
        for _ in range(5):
            bad = ModuleDecision(episode=episode, tick=tick, module_id=0, moved_dir=9, pushed_object=-1,
                                 registers=[0.0] * 4)
            decisions.publish(ModuleDecisions(decisions=[bad]))
            sent += 1
            rclpy.spin_once(node, timeout_sec=0.05)
    end = time.monotonic() + 3
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    out.write_text(json.dumps({"views": len(views), "sent": sent, "winner_readers": winners.get_subscription_count()}))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
