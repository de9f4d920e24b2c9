#!/usr/bin/env bash
# The main job over DDS, with no ROS install: evolve a tunnel controller for a
# short default (gp_node), let the swarm deploy each new winner as it is
# published (module_swarm, follow_winners), then run the final winner on the
# DDS swarm, one world node and nine module tasks, for three episodes, and check
# the costs against the in-process simulation. Runs inside a private network
# namespace (nodes/netns-run) so no DDS traffic leaves the machine.
#
#   nodes/demo.sh                 # 15 generations x 100 programs, seed 1
#   GENERATIONS=30 POPULATION=100 SEED=7 nodes/demo.sh
set -euo pipefail
cd "$(dirname "$0")/.."
generations=${GENERATIONS:-15}
population=${POPULATION:-100}
seed=${SEED:-1}
episodes=3
params=params/nodes/tunnel.yaml
out=out/demo
bin=target/release

if [ "${TELECUBE_IN_NETNS:-}" != 1 ]; then
  echo "== building the nodes (cargo build --release)"
  patches/apply
  cargo build --release --locked -p telecube_nodes -p telecube
  exec nodes/netns-run "$0" "$@"
fi

mkdir -p "$out"
# What the scripts read: the nodes' records (report_file, JSON lines), never their console lines.
rm -f "$out/swarm.jsonl" "$out/gp.jsonl" "$out/world.jsonl"
records=nodes/records.py
pids=()
trap 'kill "${pids[@]}" 2>/dev/null || true; wait 2>/dev/null || true' EXIT

echo "== starting the swarm: 9 module tasks, following gp/winner (log: $out/swarm.log)"
# Generous waits: the demo checks lockstep, and two cores run the GP meanwhile.
"$bin/module_swarm" --ros-args --params-file "$params" -p program_file:= -p program:=0.0 \
  -p follow_winners:=true -p wait_timeout:=20.0 -p report_file:="$out/swarm.jsonl" >"$out/swarm.log" 2>&1 &
pids+=($!)

echo "== 1/2 evolving a tunnel controller: $generations generations x $population programs, seed $seed"
"$bin/gp_node" --ros-args --params-file "$params" -p generations:="$generations" \
  -p population:="$population" -p seed:="$seed" -p linger:=false -p wait_for_subscribers:=10.0 \
  -p report_file:="$out/gp.jsonl" | tee "$out/gp.log"
winner=$("$records" "$out/gp.jsonl" finished --format '{winner[program]}' || true)
[ -n "$winner" ] || { echo "demo: gp_node reported no winner" >&2; exit 1; }
printf '%s\n' "$winner" >"$out/winner.sexp"

# The swarm deploys the winner at the next tick boundary; make sure it has it.
for _ in $(seq 100); do
  [ "$("$records" "$out/swarm.jsonl" program program || true)" = "$winner" ] && break
  sleep 0.1
done
echo "== the swarm runs: $("$records" "$out/swarm.jsonl" program --format \
  'new program from winner of generation {generation} (cost {cost:.3f}): {program}')"

echo "== 2/2 the winner on the DDS swarm: $episodes episodes (trace: $out/trace.jsonl)"
"$bin/lattice_world" --ros-args --params-file "$params" -p episodes:=$episodes -p tick_rate:=0.0 -p tick_deadline:=30.0 \
  -p seed:="$seed" -p trace:="$out/trace.jsonl" -p overwrite:=true -p foxglove_port:="${FOXGLOVE_PORT:-8765}" \
  -p report_file:="$out/world.jsonl" | tee "$out/world.log"

echo "== the same winner in the in-process simulation"
"$bin/telecube" run --task params/tasks/tunnel.yaml --primitives params/primitives/tunnel-gradient.yaml \
  --program "$out/winner.sexp" --seed "$seed" --trials $episodes --trace "$out/simulated.jsonl" --force
if cmp -s "$out/trace.jsonl" "$out/simulated.jsonl"; then
  echo "== lockstep: the DDS run and the simulation agree tick for tick ($(wc -l <"$out/trace.jsonl") states)"
  "$bin/telecube" render "$out/trace.jsonl" --trial 1 --out "$out/dds-trial1.gif" --force >/dev/null
  echo "== the DDS run's trial 1, animated: $out/dds-trial1.gif"
else
  echo "demo: the DDS trace differs from the simulation (compare $out/trace.jsonl and $out/simulated.jsonl)" >&2
  exit 1
fi

cat <<EOT

To watch it live from a ROS 2 Jazzy shell on the same DDS domain, start the
world with episodes:=0 (launch_py/tunnel.launch.py does) and try:
  ros2 topic echo /telecube/m004/state            # one module: cell, arms, latches, registers, gradients
  ros2 topic echo /telecube/world/cost            # the task's cost, every tick
  ros2 topic echo /telecube/swarm/gradients       # gradient levels, module to module
  ros2 param set /telecube/swarm program "(Move 0.8)"   # swap every module's program
  ros2 service call /telecube/lattice_world/pause std_srvs/srv/Trigger
  ros2 service call /telecube/lattice_world/step telecube_msgs/srv/Step "{ticks: 5}"
  ros2 service call /telecube/lattice_world/reset telecube_msgs/srv/Reset "{task_file: '', seed: 2}"
EOT
