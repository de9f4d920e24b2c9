#!/usr/bin/env bash
# What SROS2 costs: lockstep ticks per second over DDS with every node
# unsecured and secured (ROS_SECURITY_ENABLE=true, Enforce, the suite's
# keystore from nodes/keystore.sh: discovery and liveliness encrypted, every
# topic read/write-controlled and encrypted, messages signed), side by side in
# one run, ROUNDS rounds that run both in turn (the machine drifts). The world
# and one swarm process (tunnel-gradient.sexp, gradients every tick) on dense
# tunnel blocks of 9 and 100 modules; the rate leaves out tick 0 (discovery).
# Prints a Markdown table of medians (docs/PERFORMANCE.md quotes it).
#
#   benches/secure_lockstep.sh            # 9 and 100 modules, 3 rounds
#   SIZES=9 ROUNDS=1 benches/secure_lockstep.sh
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${TELECUBE_IN_NETNS:-}" != 1 ]; then
  patches/apply && cargo build --release --locked -p telecube_nodes --features security >&2
  exec nodes/netns-run "$0" "$@"
fi
bin=target/release
dir=target/bench-secure
rm -rf "$dir" && mkdir -p "$dir"
export ROS_DOMAIN_ID=91
SROS2_DOMAINS=$ROS_DOMAIN_ID nodes/keystore.sh "$dir/keystore" >/dev/null
task_file() { # N: a dense tunnel block of N modules, a few seconds of ticks
  local block world ticks
  case $1 in
    9) block="[3, 3, 1]" world="[40, 10, 2]" ticks=6000 ;;
    100) block="[10, 10, 1]" world="[40, 20, 2]" ticks=2000 ;;
    *) echo "no layout for $1 modules" >&2; exit 2 ;;
  esac
  cat >"$dir/tunnel-$1.yaml" <<EOT
name: tunnel-$1
ticks: $ticks
trials: 1
physics: { registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1, gradient_range: 5 }
scene: {size: $world, bodies: [{block: {at: [0, 0, 0], size: $block}}], objects: [{start: {in_wall: {axis: y}}}]}
cost: [{term: module_distance_to_object}]
EOT
  echo "$dir/tunnel-$1.yaml"
}
run() { # N secured|open: ticks/s
  local n=$1 mode=$2 task log=$dir/world-$1-$2.log sec_world=() sec_swarm=()
  task=$(task_file "$n")
  if [ "$mode" = secured ]; then
    export ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE=$PWD/$dir/keystore
    sec_world=(--enclave /telecube/lattice_world) sec_swarm=(--enclave /telecube/swarm)
  else
    unset ROS_SECURITY_ENABLE ROS_SECURITY_STRATEGY ROS_SECURITY_KEYSTORE
  fi
  "$bin/module_swarm" --ros-args -p task:="$task" -p program_file:=params/programs/tunnel-gradient.sexp \
    -p primitives:=params/primitives/tunnel-gradient.yaml -p wait_timeout:=30.0 "${sec_swarm[@]}" >"$dir/swarm-$n-$mode.log" 2>&1 &
  local swarm=$!
  local report=$dir/world-$n-$mode.jsonl
  rm -f "$report"
  "$bin/lattice_world" --ros-args -p task:="$task" -p episodes:=1 -p tick_rate:=0.0 -p tick_deadline:=60.0 \
    -p report_file:="$report" "${sec_world[@]}" >"$log" 2>&1 || true
  kill "$swarm" 2>/dev/null; wait "$swarm" 2>/dev/null || true
  # The world's episode record (report_file), not its console line.
  local lock; lock=$(nodes/records.py "$report" episode --format '{missed} {mismatches}' || true)
  [ "$lock" = "0 0" ] || echo "not in lockstep ($n, $mode): missed, mismatches: ${lock:-no episode}" >&2
  nodes/records.py "$report" episode ticks_per_second || true
}
median() { tr ' ' '\n' | awk 'NF' | sort -g | awk '{ v[NR] = $1 } END { if (NR) print v[int((NR + 1) / 2)]; else print "-" }'; }
rounds=${ROUNDS:-3}
echo "| modules | unsecured, ticks/s | secured, ticks/s | secured / unsecured |"
echo "|---:|---:|---:|---:|"
for n in ${SIZES:-9 100}; do
  open="" closed=""
  for ((r = 0; r < rounds; r++)); do
    open+=" $(run "$n" open)"
    closed+=" $(run "$n" secured)"
  done
  o=$(median <<<"$open") s=$(median <<<"$closed")
  echo "| $n | $o | $s | $(awk -v a="$s" -v b="$o" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "-" }') |"
done
echo
echo "(median of $rounds rounds; world and one swarm process on this machine's cores)"
