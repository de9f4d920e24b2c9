"""Check Telecube's CDR bytes against real ROS 2 Jazzy rclpy and the
telecube_msgs package built by rosidl (tests/interop/setup.sh).

usage: rclpy_check.py CASES_JSON OUT_JSON

For each case (a telecube_msgs interface, "msg/Name", "srv/Name_Request" or "action/Name_Goal", the
bytes our Rust code wrote as hex, and their values as JSON): rclpy deserializes our bytes and must find the values,
then serializes the values itself; its bytes go to OUT_JSON for the Rust side
to decode. (Bytes are not compared directly: CDR leaves padding unspecified and
Fast CDR does not zero it.)
"""
import importlib
import json
import sys
from pathlib import Path

from compare import same

from rclpy.serialization import deserialize_message, serialize_message


def message_class(interface):
    """telecube_msgs.msg.Name for "msg/Name", telecube_msgs.srv.Name.Request for "srv/Name_Request"."""
    kind, name = interface.split("/")
    if kind == "msg":
        return getattr(importlib.import_module("telecube_msgs.msg"), name)
    if kind == "action":
        action, part = name.rsplit("_", 1)
        return getattr(getattr(importlib.import_module("telecube_msgs.action"), action), part)
    service, part = name.rsplit("_", 1)
    return getattr(getattr(importlib.import_module("telecube_msgs.srv"), service), part)


def build(cls, value):
    msg = cls()
    for name, v in value.items():
        current = getattr(msg, name)
        if isinstance(v, dict):
            v = build(type(current), v)
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            # A sequence of nested messages: its element type from the field's slot.
            slot_type = cls.SLOT_TYPES[list(cls.get_fields_and_field_types()).index(name)]
            element = importlib.import_module(".".join(slot_type.value_type.namespaces)).__getattribute__(
                slot_type.value_type.name
            )
            v = [build(element, x) for x in v]
        setattr(msg, name, v)
    return msg


def main():
    cases = json.loads(Path(sys.argv[1]).read_text())
    out = []
    for case in cases:
        cls = message_class(case["interface"])
        decoded = deserialize_message(bytes.fromhex(case["hex"]), cls)
        same(decoded, case["value"], case["interface"])
        out.append({"interface": case["interface"], "hex": serialize_message(build(cls, case["value"])).hex()})
    Path(sys.argv[2]).write_text(json.dumps(out))
    print(f"{len(cases)} messages agree")


if __name__ == "__main__":
    main()
