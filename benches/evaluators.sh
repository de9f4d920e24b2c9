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
# evaluation the farm sent and received, and the share of the evaluators'
# costs that were checked (evaluated again here and compared), at check shares
# 0 (first pieces and each batch's best only), the default 0.05, and 0.2.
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
names="here one_remote here_and_one two_remote here_and_two here_and_one_share0 here_and_one_share20"
# Rounds of every configuration in turn, so that the machine's drift falls on all alike.
for round in $(seq 1 "$rounds"); do
  run here-$round
  start_evaluators 1 2; run one_remote-$round --evaluators --wait-for 1 --evaluators-only; stop_evaluators
  start_evaluators 1 2; run here_and_one-$round --evaluators --wait-for 1; stop_evaluators
  start_evaluators 2 1; run two_remote-$round --evaluators --wait-for 2 --evaluators-only; stop_evaluators
  start_evaluators 2 2; run here_and_two-$round --evaluators --wait-for 2; stop_evaluators
  start_evaluators 1 2; run here_and_one_share0-$round --evaluators --wait-for 1 --check-share 0; stop_evaluators
  start_evaluators 1 2; run here_and_one_share20-$round --evaluators --wait-for 1 --check-share 0.2; stop_evaluators
done
median() { # NAME: the median rate over the rounds, and the range
  local rates=()
  for round in $(seq 1 "$rounds"); do rates+=("$(rate "$dir/$1-$round")"); done
  python3 -c "import statistics, sys; r = sorted(map(float, sys.argv[1:])); print(f'{statistics.median(r):.0f} {r[0]:.0f}-{r[-1]:.0f}')" "${rates[@]}"
}
read -r base _ <<<"$(median here)"
echo "| evaluations on | evaluations/s (median of $rounds) | range | of this host alone | evaluated here | goal bytes / evaluation | result bytes / evaluation | evaluators' costs checked |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|"
for name in $names; do
  read -r r range <<<"$(median "$name")"
  err="$dir/$name-1.err"
  bytes=$(grep -o "to evaluators: [0-9]* goal bytes and [0-9.]* result" "$err" | awk '{print $3 " | " $7}' || true)
  share=$(grep -o "evaluated here: [0-9]* programs" "$err" | awk '{print $3}' || true)
  [ -n "$bytes" ] || bytes="- | -"
  # "by NAME: N programs in P pieces, C checked", summed over the evaluators.
  checked=$(grep -o "by [^:]*: [0-9]* programs in [0-9]* pieces, [0-9]* checked" "$err" \
    | awk '{n += $3; c += $8} END {if (n) printf "%d of %d (%.1f%%)", c, n, 100 * c / n; else print "-"}' || true)
  label=$(case $name in here) echo "this host (2 threads)";; one_remote) echo "1 evaluator (2 threads), none here";;
    here_and_one) echo "this host + 1 evaluator";; two_remote) echo "2 evaluators (1 thread each), none here";;
    here_and_two) echo "this host + 2 evaluators";;
    here_and_one_share0) echo "this host + 1 evaluator, --check-share 0";;
    here_and_one_share20) echo "this host + 1 evaluator, --check-share 0.2";; esac)
  echo "| $label | $r | $range | $(python3 -c "print(f'{$r/$base:.2f}')") | ${share:-all} | $bytes | ${checked:--} |"
  for round in $(seq 1 "$rounds"); do
    w=$(grep '^winner:' "$dir/$name-$round.out")
    [ "$w" = "$(grep '^winner:' "$dir/here-1.out")" ] || { echo "$name-$round: another winner: $w" >&2; exit 1; }
  done
done
echo
echo "(population $population, $generations generations, $rounds rounds; every run gave the same winner)"
