#!/usr/bin/env bash
# Lockstep ticks per second over DDS (rustdds on loopback, in a private network
# namespace): the world node and tunnel-like swarms of 9, 100 and 1,000 modules,
# in one swarm process and split over three. Each run is one episode of the
# tunnel reference controller (gradients every tick); the rate leaves out tick 0
# (discovery). Prints a Markdown table (docs/PERFORMANCE.md quotes it).
#
#   benches/dds_lockstep.sh            # all sizes
#   SIZES="9 100" benches/dds_lockstep.sh
#   BIN=/old/target/release PARAMS_DIR=/old/params benches/dds_lockstep.sh
#                                      # another build (and its programs), to compare side by side
# The world's episode summary line (telecube_nodes::world::EpisodeSummary) is
# where the rate comes from.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${TELECUBE_IN_NETNS:-}" != 1 ]; then
  [ -n "${BIN:-}" ] || cargo build --release --locked -p telecube-nodes >&2
  exec nodes/netns-run "$0" "$@"
fi
bin=${BIN:-target/release}
params=${PARAMS_DIR:-params}
dir=target/bench-dds
mkdir -p "$dir"
sizes=${SIZES:-9 100 1000}

# name block world ticks
layout() {
  case $1 in
    9) echo "[3, 3, 1] [40, 10, 2] 300" ;;
    100) echo "[10, 10, 1] [40, 20, 2] 100" ;;
    1000) echo "[10, 10, 10] [40, 20, 12] 20" ;;
  esac
}

task_file() {
  read -r b1 b2 b3 w1 w2 w3 ticks <<<"$(layout "$1" | tr -d '[],')"
  cat >"$dir/tunnel-$1.yaml" <<EOT
name: tunnel-$1
description: the tunnel task with $1 modules (benchmark)
ticks: $ticks
trials: 1
physics: { registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1, gradient_range: 5 }
task: { kind: tunnel, size: [$w1, $w2, $w3], block: [$b1, $b2, $b3] }
EOT
  echo "$dir/tunnel-$1.yaml"
}

# run N PROCESSES: the world's ticks/s
run() {
  local n=$1 procs=$2 task pids=() per
  task=$(task_file "$n")
  per=$(( (n + procs - 1) / procs ))
  for ((p = 0; p < procs; p++)); do
    local lo=$((p * per)) hi=$(( (p + 1) * per - 1 ))
    [ $hi -lt $n ] || hi=$((n - 1))
    "$bin/module_swarm" --ros-args -r __node:=swarm$p -p task:="$task" -p modules:="$lo-$hi" \
      -p program_file:="$params/programs/tunnel-gradient.sexp" -p primitives:="$params/primitives/tunnel-gradient.yaml" \
      -p module_topics:=false -p wait_timeout:=30.0 >"$dir/swarm-$n-$procs-$p.log" 2>&1 &
    pids+=($!)
  done
  "$bin/lattice_world" --ros-args -p task:="$task" -p episodes:=1 -p tick_rate:=0.0 -p tick_deadline:=60.0 \
    -p publish_state:=false >"$dir/world-$n-$procs.log" 2>&1
  kill "${pids[@]}" 2>/dev/null || true
  wait 2>/dev/null || true
  local line
  line=$(grep '^trial 0' "$dir/world-$n-$procs.log")
  case $line in *" 0 missed decisions, 0 gradient mismatches"*) ;; *) echo "not in lockstep: $line" >&2 ;; esac
  sed -n 's/.*; \([0-9.]*\) ticks\/s after tick 0/\1/p' <<<"$line"
}

echo "| modules | 1 swarm process | 3 swarm processes |"
echo "|---:|---:|---:|"
for n in $sizes; do
  echo "| $n | $(run "$n" 1) | $(run "$n" 3) |"
done
