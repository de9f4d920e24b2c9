#!/usr/bin/env bash
# GP evaluations per second on this machine: this host alone, and with one and
# two `evaluator` processes over DDS (rustdds on loopback, in a private network
# namespace). Everything shares the same cores, so the figures measure the
# farm's overhead, not a speedup. Each run is `telecube evolve` (the farm
# gp_node uses too) on the tunnel with the default GP settings; the rate is
# sum(evaluations) / sum(evaluation seconds) over generations 1.. from
# stats.jsonl (generation 0 overlaps discovery). Every run must give the same
# winner. Prints a Markdown table (docs/PERFORMANCE.md quotes it) and the
# bytes per evaluation the farm sent and received.
#
#   benches/evaluators.sh                     # population 1000, 10 generations
#   POPULATION=300 GENERATIONS=5 benches/evaluators.sh
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${TELECUBE_IN_NETNS:-}" != 1 ]; then
  cargo build --release --locked -p telecube -p telecube-nodes >&2
  exec nodes/netns-run "$0" "$@"
fi
bin=target/release
dir=target/bench-evaluators
rm -rf "$dir" && mkdir -p "$dir"
population=${POPULATION:-1000}
generations=${GENERATIONS:-10}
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
run here
start_evaluators 1 2; run one_remote --evaluators --wait-for 1 --evaluators-only; stop_evaluators
start_evaluators 1 2; run here_and_one --evaluators --wait-for 1; stop_evaluators
start_evaluators 2 1; run two_remote --evaluators --wait-for 2 --evaluators-only; stop_evaluators
start_evaluators 2 2; run here_and_two --evaluators --wait-for 2; stop_evaluators
base=$(rate "$dir/here")
echo "| evaluations on | evaluations/s | of this host alone | evaluated here | goal bytes / evaluation | result bytes / evaluation |"
echo "|---|---:|---:|---:|---:|---:|"
for name in here one_remote here_and_one two_remote here_and_two; do
  r=$(rate "$dir/$name")
  bytes=$(grep -o "to evaluators: [0-9]* goal bytes and [0-9.]* result" "$dir/$name.err" | awk '{print $3 " | " $7}' || true)
  share=$(grep -o "evaluated here: [0-9]* programs" "$dir/$name.err" | awk '{print $3}' || true)
  [ -n "$bytes" ] || bytes="- | -"
  label=$(case $name in here) echo "this host (2 threads)";; one_remote) echo "1 evaluator (2 threads), none here";;
    here_and_one) echo "this host + 1 evaluator";; two_remote) echo "2 evaluators (1 thread each), none here";;
    here_and_two) echo "this host + 2 evaluators";; esac)
  echo "| $label | $r | $(python3 -c "print(f'{$r/$base:.2f}')") | ${share:-all} | $bytes |"
  w=$(grep '^winner:' "$dir/$name.out")
  [ "$w" = "$(grep '^winner:' "$dir/here.out")" ] || { echo "$name: another winner: $w" >&2; exit 1; }
done
echo
echo "(population $population, $generations generations; every run gave the same winner)"
