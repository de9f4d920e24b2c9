"""One line of totals for a test run: sums libtest's `test result:` summaries
(one per test binary) in the log given, and lists the tests that failed.

usage: python3 .ci/totals.py LOG
"""
import re
import sys

text = open(sys.argv[1], errors="replace").read()
kinds = ("passed", "failed", "ignored")
totals = dict.fromkeys(kinds, 0)
binaries = 0
for line in text.splitlines():
    if line.startswith("test result: "):
        binaries += 1
        for kind in kinds:
            m = re.search(rf"(\d+) {kind}", line)
            totals[kind] += int(m.group(1)) if m else 0
failed = sorted(set(re.findall(r"^test (\S+) \.\.\. FAILED$", text, re.M)))
print(f"tests: {totals['passed']} passed, {totals['failed']} failed, {totals['ignored']} ignored, in {binaries} test binaries")
for name in failed:
    print(f"  failed: {name}")
