#!/usr/bin/env bash
# The world's tick rate after `~/reset` from the tunnel (9 modules) to a bigger
# task while the swarm runs the tunnel's modules: with the swarm running 0-8
# (the rest nobody runs) and with it following the world (no `modules`).
# Real rclpy calls the reset and counts world/cost samples for SECONDS after a
# 5 s settle (tests/interop/rclpy_user.py reset). Several builds side by side,
# in one run, inside a private network namespace:
#
#   benches/reset_rate.sh                              # this build
#   benches/reset_rate.sh /old/target/release target/release   # a baseline beside it
#   TASK=params/tasks/sort.yaml RATE=50 SECONDS_=10 benches/reset_rate.sh
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${TELECUBE_IN_NETNS:-}" != 1 ]; then
  [ $# -gt 0 ] || { patches/apply && cargo build --release --locked -p telecube_nodes >&2; }
  tests/interop/setup.sh >/dev/null
  exec nodes/netns-run "$0" "$@"
fi
eval "$(tests/interop/setup.sh 2>/dev/null)"
builds=("$@")
[ ${#builds[@]} -gt 0 ] || builds=(target/release)
task=${TASK:-params/tasks/filter.yaml}
rate=${RATE:-20}
seconds=${SECONDS_:-10}
out=target/bench-reset
mkdir -p "$out"
domain=70
echo "| build | swarm modules | ticks/s after the reset to $task (asked: $rate) |"
echo "|---|---|---|"
for bin in "${builds[@]}"; do
  for modules in "0-8" ""; do
    domain=$((domain + 1))
    export ROS_DOMAIN_ID=$domain
    "$bin/lattice_world" --ros-args -p tick_rate:="$rate" -p ticks:=1000000 -p wait_for_swarm:=3.0 \
      >"$out/world-$domain.log" 2>&1 &
    world=$!
    "$bin/module_swarm" --ros-args -p modules:="$modules" -p "program:=(Move 0.8)" >"$out/swarm-$domain.log" 2>&1 &
    swarm=$!
    sleep 3
    "$TELECUBE_PYTHON" tests/interop/rclpy_user.py reset /telecube/lattice_world "$task" "$seconds" "$out/rate-$domain.json"
    got=$("$TELECUBE_PYTHON" -c "import json,sys; print(json.load(open(sys.argv[1]))['ticks_per_second'])" "$out/rate-$domain.json")
    echo "| $bin | ${modules:-(follows the world)} | $got |"
    kill $world $swarm 2>/dev/null || true
    wait $world $swarm 2>/dev/null || true
  done
done
