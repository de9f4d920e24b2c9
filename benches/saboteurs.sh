#!/usr/bin/env bash
# Saboteurs against `telecube evolve --evaluators`: for each seed, the local run
# (no evaluators) beside runs with an honest evaluator and a saboteur
# (tests/interop/rclpy_rogue.py, real rclpy, asking a hidden honest evaluator
# for the truth): honest for its first 3 goals, then raising (x1.5), lowering
# (x0.99) or either (mixed) the costs of good programs only (those below its
# answer's median). A run counts as exact when its best.sexp and every
# generation's costs (stats.jsonl) equal the local run's; evaluators.json says
# whether the run called itself exact. At the default check share (1: every
# cost) every run must be exact; at --check-share 0.05 (the old default) the
# script counts how many are not, and how many of those called themselves
# exact (none may). Prints a Markdown table (docs/EVALUATORS.md quotes it).
#
#   benches/saboteurs.sh                    # 20 seeds, tunnel 15 generations x 80
#   RUNS=3 benches/saboteurs.sh
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${TELECUBE_IN_NETNS:-}" != 1 ]; then
  patches/apply && cargo build --release --locked -p telecube -p telecube_nodes >&2
  eval "$(tests/interop/setup.sh)"
  exec nodes/netns-run "$0" "$@"
fi
: "${TELECUBE_PYTHON:?run through this script from outside a namespace (it sets up rclpy)}"
bin=target/release
dir=target/bench-saboteurs
rm -rf "$dir" && mkdir -p "$dir"
runs=${RUNS:-20}
export ROS_DOMAIN_ID=91
pids=()
stop() {
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  pids=()
}
trap stop EXIT
"$bin/evaluator" --ros-args -r __ns:=/hidden -r __node:=behind >"$dir/behind.log" 2>&1 &
pids+=($!)
"$bin/evaluator" --ros-args -r __node:=honest >"$dir/honest.log" 2>&1 &
pids+=($!)
sleep 1
evolve() { # OUT SEED FLAGS...
  local out=$1 seed=$2; shift 2
  "$bin/telecube" evolve --population 80 --generations 15 --seed "$seed" --no-gif --out "$out" "$@" \
    >"$out.out" 2>"$out.err"
}
sabotaged() { # OUT SEED MODE FLAGS...
  local out=$1 seed=$2 mode=$3; shift 3
  rm -f "$out.ready"
  "$TELECUBE_PYTHON" tests/interop/rclpy_rogue.py /telecube/rogue/evaluate /hidden/behind/evaluate "$mode" \
    "$out.ready" >"$out.rogue" 2>&1 &
  local rogue=$!
  until [ -e "$out.ready" ]; do sleep 0.1; done
  evolve "$out" "$seed" --evaluators --wait-for 2 "$@"
  kill -KILL "$rogue"; wait "$rogue" 2>/dev/null || true
}
configs="raise:1 lower:1 mixed:1 raise:0.05 lower:0.05 mixed:0.05"
for seed in $(seq 1 "$runs"); do
  evolve "$dir/local-$seed" "$seed"
  for c in $configs; do
    mode=${c%%:*} share=${c##*:}
    sabotaged "$dir/$mode-$share-$seed" "$seed" "$mode-after:3" --check-share "$share"
  done
  echo "seed $seed done" >&2
done
python3 - "$dir" "$runs" "$configs" <<'PY'
import json, sys
from pathlib import Path
d, runs, configs = Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3].split()
def costs(run):
    return [(r["best"], r["mean"]) for r in map(json.loads, open(run / "stats.jsonl"))]
print("| saboteur | check share | runs equal to the local run | runs calling themselves exact | of those, not equal | saboteur dropped |")
print("|---|---:|---:|---:|---:|---:|")
for c in configs:
    mode, share = c.split(":")
    equal = exact = wrong_exact = dropped = 0
    for seed in range(1, runs + 1):
        local, run = d / f"local-{seed}", d / f"{mode}-{share}-{seed}"
        same = (run / "best.sexp").read_text() == (local / "best.sexp").read_text() and costs(run) == costs(local)
        report = json.load(open(run / "evaluators.json"))
        equal += same
        exact += report["exact"]
        wrong_exact += report["exact"] and not same
        dropped += "/telecube/rogue/evaluate" in report["dropped"]
    print(f"| {mode} | {share} | {equal} of {runs} | {exact} of {runs} | {wrong_exact} | {dropped} of {runs} |")
PY
