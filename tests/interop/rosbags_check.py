"""Check Telecube's CDR bytes against rosbags, an independent ROS 2 CDR codec.

usage: rosbags_check.py MSGS_PACKAGE_DIR CASES_JSON

Each case names a telecube_msgs type, gives the bytes our Rust code wrote (hex)
and the values they hold (JSON). rosbags parses the package's .msg files,
decodes the bytes and must find the same values, then encodes the values and
must produce the same bytes.
"""
import json
import math
import sys
from pathlib import Path

from rosbags.typesys import Stores, get_typestore, get_types_from_msg


def load(package: Path):
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for f in sorted((package / "msg").glob("*.msg")):
        types.update(get_types_from_msg(f.read_text(), f"telecube_msgs/msg/{f.stem}"))
    store.register(types)
    return store


def same(a, b, path="value"):
    """Compare a decoded rosbags value with the JSON the Rust side wrote."""
    if isinstance(b, dict):
        for k, v in b.items():
            same(getattr(a, k), v, f"{path}.{k}")
    elif isinstance(b, list):
        a = list(a)
        if len(a) != len(b):
            raise AssertionError(f"{path}: {len(a)} items, expected {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(b, float):
        if not (math.isclose(float(a), b, rel_tol=0, abs_tol=0) or float(a) == b):
            raise AssertionError(f"{path}: {a!r} != {b!r}")
    else:
        if a != b and not (isinstance(b, bool) and bool(a) == b):
            raise AssertionError(f"{path}: {a!r} != {b!r}")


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
    import numpy as np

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
    package, cases = Path(sys.argv[1]), json.loads(Path(sys.argv[2]).read_text())
    store = load(package)
    for case in cases:
        typename = f"telecube_msgs/msg/{case['type']}"
        ours = bytes.fromhex(case["hex"])
        decoded = store.deserialize_cdr(ours, typename)
        same(decoded, case["value"])
        theirs = bytes(store.serialize_cdr(build(store, typename, case["value"]), typename))
        if theirs != ours:
            raise AssertionError(f"{case['type']}: rosbags writes {theirs.hex()}, we wrote {ours.hex()}")
    print(f"{len(cases)} messages agree")


if __name__ == "__main__":
    main()
