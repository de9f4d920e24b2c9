"""Recordings against the live run, for tests/dds/recording.rs.

usage: recording_check.py listen NAMESPACE TICKS SECONDS OUT_JSON
    Real Jazzy rclpy subscribes to what a live run publishes (world state and
    cost, module 0's state, the swarm's gradients, the GP statistics) until the
    world state of tick TICKS arrives or SECONDS pass, and writes what it got.
usage: recording_check.py read MCAP OUT_JSON
    rosbags (its own MCAP reader, typestore from the file's ros2msg schemas)
    decodes every message of the recording, in the same shape, and says which
    of the file's standard types differ from rosbags' ROS 2 Jazzy type store.
usage: recording_check.py foxglove MCAP OUT_JSON
    Foxglove's own Python reader and ROS 2 decoder (mcap, mcap-ros2-support:
    the schema parsing Foxglove applies) decodes every message; writes the
    count per topic, each world state's tick and cost, and each channel's
    offered QoS (rosbag2's offered_qos_profiles).

Messages are compared as plain values: fields by name, arrays as lists, NaN
as the string "nan".
"""
import array
import json
import math
import sys
import time
from pathlib import Path


def plain(m):
    if hasattr(m, "get_fields_and_field_types"):  # rclpy
        return {k: plain(getattr(m, k)) for k in m.get_fields_and_field_types()}
    if hasattr(m, "__dataclass_fields__"):  # rosbags
        return {k: plain(getattr(m, k)) for k in m.__dataclass_fields__ if not k.startswith("__")}
    if hasattr(m, "__slots__") and not isinstance(m, (bytes, str)):  # mcap-ros2-support (Foxglove's decoder)
        return {k: plain(getattr(m, k)) for k in m.__slots__ if not k.startswith("_")}
    if isinstance(m, (bytes, bytearray)):
        return list(m)
    if hasattr(m, "tolist"):
        m = m.tolist()
    if isinstance(m, (list, tuple, array.array)):
        return [plain(x) for x in m]
    if isinstance(m, float) and math.isnan(m):
        return "nan"
    return m


class Collected:
    """What was seen, keyed the same way for the live run and the recording."""

    def __init__(self, ns):
        self.ns = ns
        self.got = {"state": {}, "cost": [], "m000": {}, "gradients": [], "stats": [], "winners": []}

    def add(self, topic, msg):
        ns, got = self.ns, self.got
        if topic == f"{ns}/world/state":
            got["state"][str(msg.tick)] = plain(msg)
        elif topic == f"{ns}/world/cost":
            got["cost"].append(plain(msg.data))
        elif topic == f"{ns}/m000/state":
            got["m000"][str(msg.tick)] = plain(msg)
        elif topic == f"{ns}/swarm/gradients":
            got["gradients"].extend(plain(g) for g in msg.levels)
        elif topic == f"{ns}/gp/stats":
            got["stats"].append(plain(msg))
        elif topic == f"{ns}/gp/winner":
            got["winners"].append(plain(msg))


def listen(ns, ticks, seconds, out):
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64
    from telecube_msgs.msg import GpStats, Gradients, ModuleState, WorldState

    rclpy.init()
    node = rclpy.create_node("recording_listener")
    seen = Collected(ns)
    qos = QoSProfile(depth=4096, reliability=ReliabilityPolicy.RELIABLE)
    for msg_type, name in [(WorldState, "world/state"), (Float64, "world/cost"), (ModuleState, "m000/state"),
                           (Gradients, "swarm/gradients"), (GpStats, "gp/stats")]:
        topic = f"{ns}/{name}"
        node.create_subscription(msg_type, topic, lambda m, t=topic: seen.add(t, m), qos)
    end = time.monotonic() + seconds
    while time.monotonic() < end and str(ticks) not in seen.got["state"]:
        rclpy.spin_once(node, timeout_sec=0.05)
    # The last samples of the other topics of the last tick.
    settle = time.monotonic() + 0.5
    while time.monotonic() < settle:
        rclpy.spin_once(node, timeout_sec=0.05)
    out.write_text(json.dumps(seen.got))
    node.destroy_node()
    rclpy.shutdown()


def read(mcap, out):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    jazzy = get_typestore(Stores.ROS2_JAZZY)
    counts = {}
    types = {}
    seen = None
    with AnyReader([Path(mcap)]) as reader:
        for connection in reader.connections:
            types[connection.topic] = connection.msgtype
            if connection.topic.endswith("/world/state"):
                seen = Collected(connection.topic[: -len("/world/state")])
        seen = seen or Collected("")
        for connection, _, raw in reader.messages():
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            seen.add(connection.topic, reader.deserialize(raw, connection.msgtype))
        differ = [name for name, fields in reader.typestore.fielddefs.items()
                  if name in jazzy.fielddefs and fields != jazzy.fielddefs[name]]
        standard = sorted(name for name in reader.typestore.fielddefs if name in jazzy.fielddefs)
    out.write_text(json.dumps({**seen.got, "counts": counts, "types": types, "standard": standard,
                               "differ_from_jazzy": differ}))


def foxglove(mcap_path, out):
    from mcap_ros2.reader import read_ros2_messages

    import yaml

    counts, states, qos = {}, {}, {}
    for m in read_ros2_messages(mcap_path):
        topic = m.channel.topic
        counts[topic] = counts.get(topic, 0) + 1
        # What `ros2 bag play` offers the topic with.
        offered = yaml.safe_load(m.channel.metadata.get("offered_qos_profiles", "[]")) or []
        qos[topic] = [{k: p[k] for k in ("history", "depth", "reliability", "durability")} for p in offered]
        if topic.endswith("/world/state"):
            states[str(m.ros_msg.tick)] = m.ros_msg.cost
    out.write_text(json.dumps({"counts": counts, "states": states, "qos": qos}))


if __name__ == "__main__":
    if sys.argv[1] == "listen":
        listen(sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), Path(sys.argv[5]))
    elif sys.argv[1] == "foxglove":
        foxglove(sys.argv[2], Path(sys.argv[3]))
    else:
        read(sys.argv[2], Path(sys.argv[3]))
