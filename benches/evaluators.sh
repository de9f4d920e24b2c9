#!/usr/bin/env bash
# GP evaluations per second on this machine: this host alone, and with one and
# two `evaluator` processes over DDS (rustdds on loopback, in a private network
# namespace). Everything shares the same cores, so the figures measure the
# farm's overhead, not a speedup. Each run is `telecube evolve` (the farm
# gp_node uses too) on the tunnel with the default GP settings; the rate is
# sum(evaluations) / sum(evaluation seconds) over generations 1.. from
# stats.jsonl (generation 0 overlaps discovery), the median of ROUNDS rounds
# that run every configuration in turn. Every run must give the same winner.
# Prints a Markdown table (docs/PERFORMANCE.md quotes it), the bytes per
# evaluation the farm sent and received, the share of the evaluators' costs
# that were checked (evaluated again by another taker and compared) and
# whether the run called itself exact (evaluators.json), at the default check
# share (1: every cost) and at 0.05.
#
#   benches/evaluators.sh                     # population 1000, 10 generations, 3 rounds
#   POPULATION=300 GENERATIONS=5 ROUNDS=1 benches/evaluators.sh
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${TELECUBE_IN_NETNS:-}" != 1 ]; then
  patches/apply && cargo build --release --locked -p telecube -p telecube_nodes >&2
  exec nodes/netns-run "$0" "$@"
fi
bin=target/release
dir=target/bench-evaluators
rm -rf "$dir" && mkdir -p "$dir"
population=${POPULATION:-1000}
generations=${GENERATIONS:-10}
rounds=${ROUNDS:-3}
export ROS_DOMAIN_ID=90
pids=()
stop_evaluators() {
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  pids=()
}
trap stop_evaluators EXIT
start_evaluators() { # N THREADS
  for i in $(seq 1 "$1"); do
    "$bin/evaluator" --ros-args -p "threads:=$2" >"$dir/evaluator-$i.log" 2>&1 &
    pids+=($!)
  done
  sleep 1
}
run() { # NAME FLAGS...
  local name=$1; shift
  "$bin/telecube" evolve --population "$population" --generations "$generations" --no-gif \
    --out "$dir/$name" "$@" >"$dir/$name.out" 2>"$dir/$name.err"
}
rate() {
  python3 - "$1/stats.jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])][1:]
n = sum(r["evaluations_per_second"] * r["seconds"] for r in rows)
print(f"{n / sum(r['seconds'] for r in rows):.0f}")
PY
}
names="here one_remote here_and_one here_and_one_share5 two_remote two_remote_share5 here_and_two here_and_two_share5"
# Rounds of every configuration in turn, so that the machine's drift falls on all alike.
for round in $(seq 1 "$rounds"); do
  run here-$round
  start_evaluators 1 2; run one_remote-$round --evaluators --wait-for 1 --evaluators-only; stop_evaluators
  start_evaluators 1 2; run here_and_one-$round --evaluators --wait-for 1; stop_evaluators
  start_evaluators 1 2; run here_and_one_share5-$round --evaluators --wait-for 1 --check-share 0.05; stop_evaluators
  start_evaluators 2 1; run two_remote-$round --evaluators --wait-for 2 --evaluators-only; stop_evaluators
  start_evaluators 2 1; run two_remote_share5-$round --evaluators --wait-for 2 --evaluators-only --check-share 0.05; stop_evaluators
  start_evaluators 2 2; run here_and_two-$round --evaluators --wait-for 2; stop_evaluators
  start_evaluators 2 2; run here_and_two_share5-$round --evaluators --wait-for 2 --check-share 0.05; stop_evaluators
done
python3 - "$dir" "$rounds" $names <<'PY'
import json, statistics, sys
from pathlib import Path
d, rounds, names = Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3:]
def rate(run):
    rows = [json.loads(l) for l in open(run / "stats.jsonl")][1:]  # generation 0 overlaps discovery
    return sum(r["evaluations_per_second"] * r["seconds"] for r in rows) / sum(r["seconds"] for r in rows)
labels = {
    "here": "this host (2 threads)",
    "one_remote": "1 evaluator (2 threads), none here",
    "here_and_one": "this host + 1 evaluator",
    "two_remote": "2 evaluators (1 thread each), none here",
    "here_and_two": "this host + 2 evaluators",
}
def label(name):
    base = name.removesuffix("_share5")
    return labels[base] + (", `--check-share 0.05`" if name.endswith("_share5") else "")
winner = (d / "here-1" / "best.sexp").read_text()
rates = {n: sorted(rate(d / f"{n}-{r}") for r in range(1, rounds + 1)) for n in names}
base = statistics.median(rates["here"])
print(f"| evaluations on | evaluations/s (median of {rounds}) | range | of this host alone | evaluated here | goal bytes / evaluation | result bytes / evaluation | evaluators' costs checked | called exact |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
for n in names:
    for r in range(1, rounds + 1):
        if (d / f"{n}-{r}" / "best.sexp").read_text() != winner:
            sys.exit(f"{n}-{r}: another winner")
    m = statistics.median(rates[n])
    ev = d / f"{n}-1" / "evaluators.json"
    cells = ["all", "-", "-", "-", "-"]
    if ev.exists():
        j = json.load(open(ev))
        remote = sum(t["programs"] for t in j["evaluators"].values())
        checked = sum(t["checked"] for t in j["evaluators"].values())
        cells = [str(j["here"]["programs"]),
                 f"{j['goal_bytes'] / remote:.0f}" if remote else "-",
                 f"{j['result_bytes'] / remote:.1f}" if remote else "-",
                 f"{checked} of {remote} ({100 * checked / remote:.1f}%)" if remote else "-",
                 "yes" if j["exact"] else "no"]
    print(f"| {label(n)} | {m:.0f} | {rates[n][0]:.0f}-{rates[n][-1]:.0f} | {m / base:.2f} | " + " | ".join(cells) + " |")
print()
print("(every run gave the same winner)")
PY
echo "(population $population, $generations generations, $rounds rounds)"
