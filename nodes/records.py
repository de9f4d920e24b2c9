#!/usr/bin/env python3
"""Reads a node's report file (`report_file`: one JSON object a line, each with
its "type"; docs/NODES.md "Typed output"), so scripts read records, not the
sentences the nodes print for people.

    nodes/records.py FILE TYPE [FIELD]     the last TYPE record (or its FIELD), as JSON
    nodes/records.py FILE TYPE --all       every TYPE record, one a line
    nodes/records.py FILE TYPE --format F  the last TYPE record through str.format(**record)

Exit status 1 when the file has no TYPE record (yet), 2 on bad use.
"""
import json
import sys


def records(path, kind):
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except FileNotFoundError:
        return []
    found = []
    for line in lines:
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue  # a line still being written
        if record.get("type") == kind:
            found.append(record)
    return found


def main(argv):
    if len(argv) < 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    path, kind, rest = argv[1], argv[2], argv[3:]
    found = records(path, kind)
    if not found:
        return 1
    if rest[:1] == ["--all"]:
        for r in found:
            print(json.dumps(r))
    elif rest[:1] == ["--format"] and len(rest) == 2:
        print(rest[1].format(**found[-1]))
    elif len(rest) == 1:
        value = found[-1].get(rest[0])
        print(value if isinstance(value, str) else json.dumps(value))
    elif not rest:
        print(json.dumps(found[-1]))
    else:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
