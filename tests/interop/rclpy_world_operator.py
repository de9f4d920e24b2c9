"""A real rclpy (Jazzy) node operating lattice_world, for tests/dds/swarm.rs.

usage: rclpy_world_operator.py NAMESPACE OUT_JSON

Reads world/cost (std_msgs/Float64), world/state (telecube_msgs/WorldState) and
world/markers (visualization_msgs/MarkerArray, as RViz2 would), then calls the
world's services as `ros2 service call` would: pause (std_srvs/Trigger), step 5
ticks (telecube_msgs/Step), resume, reset to seed 9 (telecube_msgs/Reset).
Writes what it saw as JSON.
"""
import json
import sys
import time
from pathlib import Path

import rclpy
from std_msgs.msg import Float64
from std_srvs.srv import Trigger
from telecube_msgs.msg import WorldState
from telecube_msgs.srv import Reset, Step
from visualization_msgs.msg import MarkerArray


def main():
    ns, out = sys.argv[1], Path(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("world_operator")
    seen = {"costs": [], "ticks": [], "markers": None}
    node.create_subscription(Float64, f"{ns}/world/cost", lambda m: seen["costs"].append(m.data), 10)
    node.create_subscription(WorldState, f"{ns}/world/state", lambda m: seen["ticks"].append(int(m.tick)), 10)

    def on_markers(m):
        seen["markers"] = [{"ns": k.ns, "type": k.type, "points": len(k.points), "colors": len(k.colors),
                            "frame": k.header.frame_id, "w": k.pose.orientation.w} for k in m.markers]
    node.create_subscription(MarkerArray, f"{ns}/world/markers", on_markers, 10)

    def call(client, request, timeout=10.0):
        end = time.monotonic() + timeout
        while not client.service_is_ready() and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        future = client.call_async(request)
        while not future.done() and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        return future.result()

    world = f"{ns}/lattice_world"
    end = time.monotonic() + 20
    while (len(seen["ticks"]) < 5 or seen["markers"] is None) and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    got = {"costs": seen["costs"][:5], "markers": seen["markers"]}
    r = call(node.create_client(Trigger, f"{world}/pause"), Trigger.Request())
    got["pause"] = r and {"success": r.success, "message": r.message}
    r = call(node.create_client(Step, f"{world}/step"), Step.Request(ticks=5))
    got["step"] = r and {"success": r.success, "tick": int(r.tick), "cost": r.cost}
    r = call(node.create_client(Step, f"{world}/step"), Step.Request(ticks=1))
    got["step_again"] = r and {"success": r.success, "tick": int(r.tick)}
    r = call(node.create_client(Trigger, f"{world}/resume"), Trigger.Request())
    got["resume"] = r and {"success": r.success, "message": r.message}
    reset = node.create_client(Reset, f"{world}/reset")
    r = call(reset, Reset.Request(task_file="no/such.yaml", seed=1))
    got["bad_reset"] = r and {"success": r.success, "message": r.message}
    r = call(reset, Reset.Request(task_file="", seed=9))
    got["reset"] = r and {"success": r.success, "message": r.message}
    seen["ticks"].clear()
    end = time.monotonic() + 1
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    got["ticks_after_reset"] = seen["ticks"][:10]
    out.write_text(json.dumps(got))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
