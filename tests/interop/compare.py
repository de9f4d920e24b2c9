"""Shared by the interop checks: compare a decoded ROS message with the JSON
values the Rust side wrote."""


def same(a, b, path="value"):
    """Raise AssertionError at the first field where message `a` differs from JSON `b`."""
    if isinstance(b, dict):
        for k, v in b.items():
            same(getattr(a, k), v, f"{path}.{k}")
    elif isinstance(b, list):
        a = list(a)
        if len(a) != len(b):
            raise AssertionError(f"{path}: {len(a)} items, expected {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(b, bool):
        if bool(a) != b:
            raise AssertionError(f"{path}: {a!r} != {b!r}")
    elif a != b:
        raise AssertionError(f"{path}: {a!r} != {b!r}")
