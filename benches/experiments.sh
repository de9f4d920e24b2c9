#!/usr/bin/env bash
# Experiment throughput against a baseline build, in one run on one machine:
# the same `telecube evolve` of each Figure 4 condition (150 generations,
# params/gp/fig4.yaml) and of one Figure 2 run (with ReadSensorShouldPass,
# 50 generations, params/gp/fig2.yaml),
# each by the baseline and by this checkout, in turn, ROUNDS times
# (interleaved, so the machine's load falls on both). Each pair must give the
# same result to the last digit (stats.csv's cost columns and best.sexp).
# Prints the median seconds of each and their ratio (docs/PERFORMANCE.md
# quotes it).
#
#   git worktree add /tmp/base <commit> && (cd /tmp/base && patches/apply && cargo build --release -p telecube)
#   BASE=/tmp/base/target/release/telecube benches/experiments.sh
#   ROUNDS=1 GENERATIONS=30 BASE=... benches/experiments.sh      # a quick look
set -euo pipefail
cd "$(dirname "$0")/.."
: "${BASE:?BASE=path of the baseline telecube binary}"
NEW=${NEW:-target/release/telecube}
[ -n "${NEW_BUILT:-}" ] || { patches/apply && cargo build --release --locked -p telecube >&2; }
rounds=${ROUNDS:-3}
seed=${SEED:-5}
dir=target/bench-experiments
rm -rf "$dir" && mkdir -p "$dir"
cases=(
  "fig4-nocomm|params/tasks/tunnel.yaml|params/primitives/tunnel-nocomm.yaml|params/gp/fig4.yaml|150"
  "fig4-messaging|params/tasks/tunnel.yaml|params/primitives/tunnel-messaging.yaml|params/gp/fig4.yaml|150"
  "fig4-gradients|params/tasks/tunnel.yaml|params/primitives/tunnel-gradient.yaml|params/gp/fig4.yaml|150"
  "fig2-with|params/tasks/filter.yaml|params/primitives/membrane-shouldpass.yaml|params/gp/fig2.yaml|50"
)
median() { sort -n | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2] + v[NR/2+1]) / 2}'; }
for r in $(seq 1 "$rounds"); do
  for c in "${cases[@]}"; do
    IFS='|' read -r name task set gp generations <<<"$c"
    generations=${GENERATIONS:-$generations}
    for who in base new; do
      bin=$BASE; [ $who = new ] && bin=$NEW
      out=$dir/$name-$who-$r
      start=$(date +%s.%N)
      "$bin" evolve --task "$task" --primitives "$set" --gp "$gp" --generations "$generations" \
        --seed "$seed" --out "$out" --no-gif >/dev/null 2>"$out.log"
      end=$(date +%s.%N)
      echo "$name $who $r $(echo "$end - $start" | bc)" | tee -a "$dir/times.txt" >&2
    done
    # Same result to the last digit: every cost column of every generation, and the winner.
    if ! diff <(cut -d, -f1-9 "$dir/$name-base-$r/stats.csv") <(cut -d, -f1-9 "$dir/$name-new-$r/stats.csv") >/dev/null \
      || ! diff "$dir/$name-base-$r/best.sexp" "$dir/$name-new-$r/best.sexp" >/dev/null; then
      echo "$name round $r: the baseline and this build give different results" >&2
      exit 1
    fi
  done
done
echo "| run | baseline s | this build s | speed-up |"
echo "|---|---:|---:|---:|"
for c in "${cases[@]}"; do
  IFS='|' read -r name task set gp generations <<<"$c"
  generations=${GENERATIONS:-$generations}
  b=$(awk -v n="$name" '$1 == n && $2 == "base" {print $4}' "$dir/times.txt" | median)
  t=$(awk -v n="$name" '$1 == n && $2 == "new" {print $4}' "$dir/times.txt" | median)
  echo "| $name ($generations generations, seed $seed, median of $rounds) | $b | $t | $(echo "scale=2; $b / $t" | bc) |"
done
