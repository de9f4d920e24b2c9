#!/usr/bin/env python3
"""The longest Rust functions under the given folders (lines from `fn` to its
closing brace, strings and comments left out of the brace count).

    .ci/longest_functions.py [--max N] [--except NAME ...] FOLDER...

Prints the fifteen longest; with --max, exits 1 if any function but those
named after --except is longer than N lines (docs/ARCHITECTURE.md: no
function in nodes/ over 80 lines, a primitive-per-arm match excepted)."""
import re, sys, pathlib

FN = re.compile(r'^\s*(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?fn\s+(\w+)')

def strip(line, state):
    """The line with strings, chars and comments blanked; state carries block comments."""
    out, i, n = [], 0, len(line)
    while i < n:
        if state['block']:
            j = line.find('*/', i)
            if j < 0: return ''.join(out)
            state['block'] = False; i = j + 2; continue
        c = line[i]
        if state['str']:
            if c == '\\': i += 2; continue
            if c == '"': state['str'] = False
            i += 1; continue
        if line.startswith('//', i): break
        if line.startswith('/*', i): state['block'] = True; i += 2; continue
        if c == '"': state['str'] = True; i += 1; continue
        if c == "'" :
            m = re.match(r"'(\\.|[^\\'])'", line[i:])
            if m: i += len(m.group(0)); continue
        out.append(c); i += 1
    return ''.join(out)

def functions(path):
    lines = path.read_text().splitlines()
    state = {'block': False, 'str': False}
    clean = [strip(l, state) for l in lines]
    found = []
    for k, l in enumerate(clean):
        m = FN.match(l)
        if not m: continue
        depth, opened = 0, False
        for j in range(k, len(clean)):
            for ch in clean[j]:
                if ch == '{': depth += 1; opened = True
                elif ch == '}': depth -= 1
                elif ch == ';' and not opened and depth == 0: break
            else:
                if opened and depth == 0:
                    found.append((j - k + 1, f"{path}:{k+1}", m.group(6))); break
                continue
            break
    return found

args = sys.argv[1:]
limit, excepted, roots = None, set(), []
while args:
    a = args.pop(0)
    if a == '--max':
        limit = int(args.pop(0))
    elif a == '--except':
        excepted.add(args.pop(0))
    else:
        roots.append(a)
allf = []
for root in roots or ['nodes/src']:
    for p in sorted(pathlib.Path(root).rglob('*.rs')):
        allf += functions(p)
allf.sort(reverse=True)
for n, where, name in allf[:15]:
    print(f"{n:5} {name:32} {where}")
over = [f for f in allf if limit is not None and f[0] > limit and f[2] not in excepted]
for n, where, name in over:
    print(f"longest_functions: {name} at {where} has {n} lines, over {limit}", file=sys.stderr)
sys.exit(1 if over else 0)
