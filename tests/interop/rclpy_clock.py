"""Simulated time with real rclpy (Jazzy), for tests/dds/clock.rs.

usage: rclpy_clock.py follow OUT_JSON
    An rclpy node with use_sim_time=true: its clock must follow the world's
    /clock (rosgraph_msgs/Clock) as the world ticks. Records its clock's
    readings over 3 s and the /clock samples it sees.
usage: rclpy_clock.py drive NAMESPACE OUT_JSON
    Publishes /clock at 42.5 s itself, steps a paused world once through
    NAMESPACE/lattice_world/step, and records the stamp of the world's
    markers: a world with use_sim_time=true stamps them in the time /clock gives
    (0 before the first /clock, as rcl). "stamps": every markers sample from
    the start; "latched": what a transient-local reader that joins after 2 s
    of /clock gets before the step (the world re-stamps its latched markers
    when /clock moves).
"""
import json
import sys
import time
from pathlib import Path

import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock
from telecube_msgs.srv import Step
from visualization_msgs.msg import MarkerArray


def spin_for(node, seconds, until=lambda: False):
    end = time.monotonic() + seconds
    while time.monotonic() < end and not until():
        rclpy.spin_once(node, timeout_sec=0.05)


def follow(out):
    node = rclpy.create_node("sim_time_follower", parameter_overrides=[Parameter("use_sim_time", value=True)])
    clocks = []
    node.create_subscription(Clock, "/clock", lambda m: clocks.append(m.clock.sec + m.clock.nanosec * 1e-9), 10)
    readings = []
    end = time.monotonic() + 3.0
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
        readings.append(node.get_clock().now().nanoseconds * 1e-9)
    out.write_text(json.dumps({"readings": readings, "clocks": clocks}))
    node.destroy_node()


def drive(ns, out):
    node = rclpy.create_node("sim_time_driver")
    clock = node.create_publisher(Clock, "/clock", 10)
    stamps = []
    node.create_subscription(MarkerArray, f"{ns}/world/markers", lambda m: stamps.append(
        m.markers[0].header.stamp.sec + m.markers[0].header.stamp.nanosec * 1e-9) if m.markers else None, 10)
    step = node.create_client(Step, f"{ns}/lattice_world/step")
    end = time.monotonic() + 20
    while not step.service_is_ready() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    for _ in range(20):  # let the world match /clock and take the time
        clock.publish(Clock(clock=Time(sec=42, nanosec=500_000_000)))
        spin_for(node, 0.1)
    latched = []
    late = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(MarkerArray, f"{ns}/world/markers", lambda m: latched.append(
        m.markers[0].header.stamp.sec + m.markers[0].header.stamp.nanosec * 1e-9) if m.markers else None, late)
    spin_for(node, 5, until=lambda: latched)
    latched = list(latched)  # before the step
    future = step.call_async(Step.Request(ticks=1))
    spin_for(node, 10, until=lambda: future.done() and stamps)
    spin_for(node, 0.5)
    out.write_text(json.dumps({"stamps": stamps, "latched": latched, "stepped": future.done()}))
    node.destroy_node()


def main():
    rclpy.init()
    if sys.argv[1] == "follow":
        follow(Path(sys.argv[2]))
    else:
        drive(sys.argv[2], Path(sys.argv[3]))
    rclpy.shutdown()


if __name__ == "__main__":
    main()
