"""Check Telecube's CDR bytes against rosbags, an independent ROS 2 CDR codec.

usage: rosbags_check.py MSGS_PACKAGE_DIR CASES_JSON OUT_JSON

Each case names an interface ("msg/Name" or "srv/Name_Request"/"_Response"),
gives the bytes our Rust code wrote (hex) and the values they hold (JSON).
rosbags parses the package's .msg and .srv files, decodes our bytes and must find
the same values; it then encodes the values itself, and its bytes go to OUT_JSON
for the Rust side to compare.
"""
import json
import sys
from pathlib import Path

from compare import same

import numpy as np
from rosbags.typesys import Stores, get_typestore, get_types_from_msg


def load(package: Path):
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for f in sorted((package / "msg").glob("*.msg")):
        types.update(get_types_from_msg(f.read_text(), f"telecube_msgs/msg/{f.stem}"))
    for f in sorted((package / "srv").glob("*.srv")):
        lines = f.read_text().splitlines()
        split = next(i for i, line in enumerate(lines) if line.strip() == "---")
        for part, text in (("Request", lines[:split]), ("Response", lines[split + 1:])):
            # get_types_from_msg files any name under <pkg>/.../msg/: rename to the srv name.
            for name, definition in get_types_from_msg("\n".join(text), f"telecube_msgs/srv/{f.stem}_{part}").items():
                types[f"telecube_msgs/srv/{name.rsplit('/', 1)[1]}"] = definition
    for f in sorted((package / "action").glob("*.action")):
        parts = f.read_text().split("\n---\n")
        for part, text in zip(("Goal", "Result", "Feedback"), parts):
            for name, definition in get_types_from_msg(text, f"telecube_msgs/action/{f.stem}_{part}").items():
                types[f"telecube_msgs/action/{name.rsplit('/', 1)[1]}"] = definition
    store.register(types)
    return store


NUMPY_TYPES = {
    "bool": "bool", "uint8": "uint8", "int8": "int8", "uint16": "uint16", "int16": "int16",
    "uint32": "uint32", "int32": "int32", "uint64": "uint64", "int64": "int64",
    "float32": "float32", "float64": "float64",
}


def build(store, typename, value):
    """A rosbags message object of `typename` holding the JSON `value`, for encoding."""
    _consts, fields = store.fielddefs[typename]
    return store.types[typename](**{name: convert(store, desc, value[name]) for name, desc in fields})


def convert(store, desc, v):
    """One field: base values as they are, nested messages built, arrays and
    sequences of numbers as numpy arrays (what rosbags expects)."""
    nodetype, detail = int(desc[0]), desc[1]
    if nodetype == 1:  # BASE
        return v
    if nodetype == 2:  # NAME: a nested message
        return build(store, detail, v)
    inner, _length = detail  # ARRAY (3) or SEQUENCE (4)
    if int(inner[0]) == 1 and inner[1][0] in NUMPY_TYPES:
        return np.array(v, dtype=NUMPY_TYPES[inner[1][0]])
    return [convert(store, inner, x) for x in v]


def main():
    package, cases, out_path = Path(sys.argv[1]), json.loads(Path(sys.argv[2]).read_text()), Path(sys.argv[3])
    store = load(package)
    out = []
    for case in cases:
        typename = f"telecube_msgs/{case['interface']}"
        decoded = store.deserialize_cdr(bytes.fromhex(case["hex"]), typename)
        same(decoded, case["value"], case["interface"])
        theirs = bytes(store.serialize_cdr(build(store, typename, case["value"]), typename))
        out.append({"interface": case["interface"], "hex": theirs.hex()})
    out_path.write_text(json.dumps(out))
    print(f"{len(cases)} messages agree")


if __name__ == "__main__":
    main()
