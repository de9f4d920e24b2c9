#!/usr/bin/env bash
# Lockstep ticks per second over DDS (rustdds on loopback, in a private network
# namespace), side by side with a baseline in real ROS 2 Jazzy rclpy, in one run.
#
# Ours: lattice_world and module_swarm with the full protocol (neighbour
# messages, gradients, mNNN/state on, world state and markers on; states at
# most STATE_RATE a second), dense tunnel blocks of 9 to 10,000 modules running
# tunnel-gradient.sexp (gradients every tick, range 5), the modules in one swarm
# process and split over three. The rate leaves out tick 0 (discovery).
# rclpy: benches/rclpy_lockstep.py, the same sizes and processes: a world and N
# modules exchanging one sample each way per tick on shared topics
# (EventsExecutor), and the same exchange batched (one sample per process per
# direction, as ours does). Needs tests/interop/setup.sh's venv.
#
# Prints a Markdown table and writes target/bench-dds/lockstep.csv (ticks/s,
# CPU time per module-tick with start-up included, peak resident memory) and
# its plot, lockstep.svg (benches/plot_lockstep.awk).
#
#   benches/dds_lockstep.sh                 # all sizes, one round
#   SIZES="9 100" ROUNDS=3 benches/dds_lockstep.sh   # the median of 3 rounds
#   RCLPY=0 benches/dds_lockstep.sh         # ours only
#   SOAK=60 SIZES="1000 10000" benches/dds_lockstep.sh
#                                           # resident memory every 5 s of a 60 s run instead
#   SIZES=10000 PROCS=3 TICKS=300 benches/dds_lockstep.sh   # one case, 300 ticks
#   BIN=/old/target/release PARAMS_DIR=/old/params benches/dds_lockstep.sh
#                                           # another build (and its programs), to compare side by side
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${TELECUBE_IN_NETNS:-}" != 1 ]; then
  [ -n "${BIN:-}" ] || { patches/apply && cargo build --release --locked -p telecube_nodes >&2; }
  if [ "${RCLPY:-1}" = 1 ]; then
    interop_env=$(tests/interop/setup.sh)
    eval "$interop_env"
  fi
  exec nodes/netns-run "$0" "$@"
fi
bin=${BIN:-target/release}
params=${PARAMS_DIR:-params}
dir=target/bench-dds
mkdir -p "$dir"
sizes=${SIZES:-9 100 1000 10000}
rounds=${ROUNDS:-1}
state_rate=${STATE_RATE:-30}
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-90}

# modules -> block, world, ticks (a few seconds of ticking each)
layout() {
  case $1 in
    9) echo "[3, 3, 1] [40, 10, 2] 6000" ;;
    100) echo "[10, 10, 1] [40, 20, 2] 2000" ;;
    1000) echo "[10, 10, 10] [40, 20, 12] 400" ;;
    10000) echo "[25, 20, 20] [70, 30, 24] 40" ;;
    *) echo "no layout for $1 modules" >&2; exit 2 ;;
  esac
}

task_file() {
  local n=$1 ticks=${2:-}
  read -r b1 b2 b3 w1 w2 w3 t <<<"$(layout "$n" | tr -d '[],')"
  cat >"$dir/tunnel-$n.yaml" <<EOT
name: tunnel-$n
description: a dense tunnel block of $n modules (benchmark)
ticks: ${ticks:-$t}
trials: 1
physics: { registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1, gradient_range: 5 }
scene: {size: [$w1, $w2, $w3], bodies: [{block: {at: [0, 0, 0], size: [$b1, $b2, $b3]}}], objects: [{start: {in_wall: {axis: y}}}]}
cost: [{term: module_distance_to_object}]
EOT
  echo "$dir/tunnel-$n.yaml"
}

# CPU seconds (user + system) and peak resident KiB of a live process.
cpu_of() { awk '{ printf "%.3f", ($14 + $15) / 100 }' "/proc/$1/stat" 2>/dev/null || echo 0; }
peak_of() { awk '/VmHWM/ { print $2 }' "/proc/$1/status" 2>/dev/null || echo 0; }
rss_of() { awk '/VmRSS/ { print $2 }' "/proc/$1/status" 2>/dev/null || echo 0; }


start_swarms() { # N PROCESSES TASK: pids on stdout
  local n=$1 procs=$2 task=$3 per=$(( ($1 + $2 - 1) / $2 ))
  for ((p = 0; p < procs; p++)); do
    local lo=$((p * per)) hi=$(( (p + 1) * per - 1 ))
    [ $hi -lt $n ] || hi=$((n - 1))
    "$bin/module_swarm" --ros-args -r __node:=swarm$p -p task:="$task" -p modules:="$lo-$hi" \
      -p program_file:="$params/programs/tunnel-gradient.sexp" -p primitives:="$params/primitives/tunnel-gradient.yaml" \
      -p module_topics:=true -p state_rate:="$state_rate" -p wait_timeout:=30.0 \
      >"$dir/swarm-$n-$procs-$p.log" 2>&1 &
    echo $!
  done
}

# ours N PROCESSES: "ticks/s cpu_us_per_module_tick world_peak_mib swarm_peak_mib"
ours() {
  local n=$1 procs=$2 task pids world cpu=0 wcpu=0 wpeak=0 speak=0 ticks
  task=$(task_file "$n" "${TICKS:-}")
  ticks=$(sed -n 's/^ticks: //p' "$task")
  mapfile -t pids < <(start_swarms "$n" "$procs" "$task")
  local report=$dir/world-$n-$procs.jsonl
  rm -f "$report"
  "$bin/lattice_world" --ros-args -p task:="$task" -p episodes:=1 -p tick_rate:=0.0 -p tick_deadline:=60.0 \
    -p publish_state:=true -p state_rate:="$state_rate" -p report_file:="$report" >"$dir/world-$n-$procs.log" 2>&1 &
  world=$!
  while kill -0 "$world" 2>/dev/null; do
    local c p
    c=$(cpu_of "$world"); [ "$c" = 0 ] || wcpu=$c
    p=$(peak_of "$world"); [ "${p:-0}" = 0 ] || wpeak=$p
    sleep 0.1
  done
  wait "$world" || true
  for pid in "${pids[@]}"; do
    cpu=$(awk -v a="$cpu" -v b="$(cpu_of "$pid")" 'BEGIN { print a + b }')
    local p; p=$(peak_of "$pid"); [ "${p:-0}" -le "$speak" ] || speak=$p
  done
  kill "${pids[@]}" 2>/dev/null || true
  wait 2>/dev/null || true
  # The world's episode record (report_file), not its console line.
  local lock rate
  lock=$(nodes/records.py "$report" episode --format '{missed} {mismatches}' || true)
  [ "$lock" = "0 0" ] || echo "not in lockstep ($n, $procs): missed, mismatches: ${lock:-no episode}" >&2
  rate=$(nodes/records.py "$report" episode ticks_per_second || true)
  awk -v r="${rate:-0}" -v c="$cpu" -v w="$wcpu" -v t="$ticks" -v n="$n" -v wp="$wpeak" -v sp="$speak" \
    'BEGIN { printf "%s %.2f %.0f %.0f\n", r, (c + w) * 1e6 / (t * n), wp / 1024, sp / 1024 }'
}

# rclpy N PROCESSES [--batched]: ticks/s
rclpy() {
  local n=$1 procs=$2 ticks
  ticks=$(layout "$n" | awk '{ print $NF }')
  [ "$n" -lt 10000 ] || ticks=20
  [ "$n" -lt 1000 ] || ticks=$((ticks / 4))
  local report=$dir/rclpy-$n-$procs.jsonl
  rm -f "$report"
  "$TELECUBE_PYTHON" benches/rclpy_lockstep.py run --modules "$n" --processes "$procs" --ticks "$ticks" "${@:3}" \
    --report "$report" >/dev/null 2>"$dir/rclpy-$n-$procs.log" || true
  nodes/records.py "$report" lockstep ticks_per_second || true
}

median() { tr ' ' '\n' | awk 'NF' | sort -g | awk '{ v[NR] = $1 } END { if (NR) print v[int((NR + 1) / 2)]; else print "-" }'; }

# SOAK=S: resident memory of the world and the swarm every 5 s of an S-second run.
if [ -n "${SOAK:-}" ]; then
  echo "| modules | seconds | world RSS (MiB) | swarm RSS (MiB) |"
  echo "|---:|---:|---:|---:|"
  for n in $sizes; do
    task=$(task_file "$n" 1000000)
    mapfile -t pids < <(start_swarms "$n" 1 "$task")
    "$bin/lattice_world" --ros-args -p task:="$task" -p episodes:=0 -p tick_rate:=0.0 -p tick_deadline:=60.0 \
      -p publish_state:=true -p state_rate:="$state_rate" >"$dir/soak-$n.log" 2>&1 &
    world=$!
    for ((s = 5; s <= SOAK; s += 5)); do
      sleep 5
      echo "| $n | $s | $(( $(rss_of "$world") / 1024 )) | $(( $(rss_of "${pids[0]}") / 1024 )) |"
    done
    kill -INT "$world" "${pids[@]}" 2>/dev/null || true
    wait 2>/dev/null || true
  done
  exit 0
fi

csv=$dir/lockstep.csv
echo "modules,processes,ours_ticks_per_s,ours_cpu_us_per_module_tick,world_peak_mib,swarm_peak_mib,rclpy_ticks_per_s,rclpy_batched_ticks_per_s" >"$csv"
echo "| modules | swarm processes | ours, ticks/s | rclpy, ticks/s | ours / rclpy | rclpy batched, ticks/s | ours / batched | ours, CPU µs per module-tick | peak RSS world / swarm (MiB) |"
echo "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for n in $sizes; do
  for procs in ${PROCS:-1 3}; do
    ours_rates="" cpus="" peaks="" rclpy_rates="" batched_rates=""
    for ((r = 0; r < rounds; r++)); do
      read -r rate cpu wpeak speak <<<"$(ours "$n" "$procs")"
      ours_rates+=" $rate" cpus+=" $cpu" peaks="$wpeak / $speak"
      if [ "${RCLPY:-1}" = 1 ] && [ "$n" -le 1000 ]; then
        rclpy_rates+=" $(rclpy "$n" "$procs")"
        batched_rates+=" $(rclpy "$n" "$procs" --batched)"
      fi
    done
    o=$(median <<<"$ours_rates") c=$(median <<<"$cpus") p=$(median <<<"$rclpy_rates") b=$(median <<<"$batched_rates")
    ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (b + 0 > 0) printf "%.1f", a / b; else print "-" }'; }
    echo "| $n | $procs | $o | $p | $(ratio "$o" "$p") | $b | $(ratio "$o" "$b") | $c | $peaks |"
    echo "$n,$procs,$o,$c,${peaks% / *},${peaks#* / },$p,$b" >>"$csv"
  done
done
awk -f benches/plot_lockstep.awk "$csv" >"$dir/lockstep.svg"
echo "(written to $csv and $dir/lockstep.svg)" >&2
