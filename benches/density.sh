#!/usr/bin/env bash
# The cost of a module-tick against the swarm's size, in one run on one
# machine: `telecube run` of tunnel-gradient.sexp (gradients every tick, range
# 5, the bench's physics) on the 9-module tunnel and on cubes of modules
# laid out in a tunnel four sides long (the issue's runs: 10^3 over 600 ticks
# from the start, 22^3 and larger over 300), and of paper-filter.sexp on a
# filtering membrane of 10,082 modules (71 x 71, 3 layers). Each run is timed
# in CPU seconds (user + system; single-threaded) and its peak resident
# memory read; a module-tick's cost is divided by the 9-module tunnel's of
# the same round. With BASE= (a baseline telecube binary), each run is also
# made by it, in turn (interleaved, so the machine's load falls on both), and
# must give the same costs to the last digit.
#
# Prints a Markdown table (medians of ROUNDS) and writes
# target/bench-density/density.csv and its plot density.svg
# (benches/plot_density.awk).
#
#   benches/density.sh                            # every size, one round
#   SIZES="9 1000 10648" ROUNDS=3 benches/density.sh
#   BASE=/tmp/base/target/release/telecube SIZES="9 1000" benches/density.sh
set -euo pipefail
cd "$(dirname "$0")/.."
NEW=${NEW:-target/release/telecube}
[ -n "${NEW_BUILT:-}" ] || { patches/apply && cargo build --release --locked -p telecube >&2; }
rounds=${ROUNDS:-1}
sizes=${SIZES:-9 125 1000 10648 103823 1000000 membrane}
dir=target/bench-density
mkdir -p "$dir"
physics='{ registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1, gradient_range: 5 }'

# A size's task file and program.
task() {
  local n=$1 f=$dir/$1.yaml
  case $n in
    9) printf 'name: tunnel\nticks: 300000\ntrials: 3\nphysics: %s\nscene: {size: [40, 10, 2], bodies: [{block: {at: [0, 0, 0], size: [3, 3, 1]}}], objects: [{start: {in_wall: {axis: y}}}]}\ncost: [{term: module_distance_to_object}]\n' "$physics" >"$f" ;;
    membrane) sed -e 's/width: 8/width: 71/' -e 's/depth: 8/depth: 71/' -e 's/^ticks: .*/ticks: 300/' -e 's/^trials: .*/trials: 3/' params/tasks/filter.yaml >"$f" ;;
    *)
      local s ticks trials
      s=$(awk -v n="$n" 'BEGIN { s = int(n ^ (1 / 3) + 0.5); print s }')
      [ $((s * s * s)) = "$n" ] || { echo "$n is not a cube" >&2; exit 2; }
      # Trials (each laid out anew from the start) so that a run takes a second or more.
      case $n in 125) ticks=6000 trials=2 ;; 1000) ticks=600 trials=5 ;; *) ticks=300 trials=1 ;; esac
      printf 'name: block\nticks: %d\ntrials: %d\nphysics: %s\nscene: {size: [%d, %d, %d], bodies: [{block: {at: [0, 0, 0], size: [%d, %d, %d]}}], objects: [{start: {in_wall: {axis: y}}}]}\ncost: [{term: module_distance_to_object}]\n' \
        "$ticks" "$trials" "$physics" $((4 * s)) $((2 * s)) $((s + 2)) "$s" "$s" "$s" >"$f" ;;
  esac
  echo "$f"
}
program() { [ "$1" = membrane ] && echo params/programs/paper-filter.sexp || echo params/programs/tunnel-gradient.sexp; }
# modules, and module-ticks (modules x ticks x trials), of a task file
module_ticks() {
  awk '/^ticks:/ { t = $2 } /^trials:/ { k = $2 } /block:/ { gsub(/[^0-9,]/, "", $0); n = split($0, v, ","); m = v[n - 2] * v[n - 1] * v[n] }
       /width:/ { w = $2 } /depth:/ { d = $2 } /layers:/ { l = $2 } /hole_period:/ { h = $2 }
       END { if (!m) { for (z = 0; z < l; z++) for (y = 0; y < d; y++) for (x = 0; x < w; x++) m += ((x + y + z) % h != 0) }
             print m, t * k * m }' "$1"
}
# One timed run: prints "cpu_seconds max_rss_kb" and leaves the costs in $dir/out.json.
timed() {
  local bin=$1 t=$2 p=$3
  /usr/bin/time -f '%U %S %M' -o "$dir/time" "$bin" run --task "$t" --program "$p" --json >"$dir/out.json"
  awk '{ printf "%.3f %d\n", $1 + $2, $3 }' "$dir/time"
}
median() { sort -n | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2] + v[NR/2+1]) / 2}'; }

builds=(now)
[ -n "${BASE:-}" ] && builds+=(base)
: >"$dir/runs"
for round in $(seq "$rounds"); do
  for n in $sizes; do
    t=$(task "$n")
    p=$(program "$n")
    for b in "${builds[@]}"; do
      bin=$NEW
      [ "$b" = base ] && bin=$BASE
      read -r cpu rss <<<"$(timed "$bin" "$t" "$p")"
      cp "$dir/out.json" "$dir/$n.$b.json"
      echo "$round $n $b $cpu $rss" >>"$dir/runs"
      echo "round $round: $n modules, $b: $cpu s CPU, $rss KB" >&2
    done
    if [ -n "${BASE:-}" ] && ! cmp -s "$dir/$n.now.json" "$dir/$n.base.json"; then
      echo "$n modules: the builds disagree: $(cat "$dir/$n.now.json") against $(cat "$dir/$n.base.json")" >&2
      exit 1
    fi
  done
done

# ns per module-tick, each over the same round's 9-module tunnel, medians.
echo "build,modules,ticks,module_ticks,cpu_s,ns_per_module_tick,ratio_to_tunnel,max_rss_kb,bytes_per_module" >"$dir/density.csv"
for b in "${builds[@]}"; do
  tunnel_rss=$(awk -v b="$b" '$2 == 9 && $3 == b { print $5 }' "$dir/runs" | median)
  for n in $sizes; do
    read -r m mt <<<"$(module_ticks "$dir/$n.yaml")"
    cpu=$(awk -v n="$n" -v b="$b" '$2 == n && $3 == b { print $4 }' "$dir/runs" | median)
    rss=$(awk -v n="$n" -v b="$b" '$2 == n && $3 == b { print $5 }' "$dir/runs" | median)
    ratio=$(awk -v n="$n" -v b="$b" -v mt="$mt" -v tmt="$(module_ticks "$dir/9.yaml" | cut -d' ' -f2)" '
      $3 == b && $2 == 9 { tun[$1] = $4 / tmt } $3 == b && $2 == n { own[$1] = $4 / mt }
      END { for (r in own) print own[r] / tun[r] }' "$dir/runs" | median)
    t=$(awk '/^ticks:/ { print $2 }' "$dir/$n.yaml")
    awk -v b="$b" -v n="$n" -v m="$m" -v t="$t" -v mt="$mt" -v cpu="$cpu" -v ratio="$ratio" -v rss="$rss" -v trss="$tunnel_rss" 'BEGIN {
      printf "%s,%d,%d,%d,%.3f,%.1f,%.2f,%d,%s\n", b, m, t, mt, cpu, cpu / mt * 1e9, ratio, rss,
        (m >= 1000 ? sprintf("%.0f", (rss - trss) * 1024 / m) : "") }' >>"$dir/density.csv"
  done
done
awk -f benches/plot_density.awk "$dir/density.csv" >"$dir/density.svg"
echo "| build | modules | ticks a trial | ns per module-tick (CPU) | x the 9-module tunnel | peak memory | bytes per module |"
echo "|---|---:|---:|---:|---:|---:|---:|"
tail -n +2 "$dir/density.csv" | awk -F, '{ printf "| %s | %s | %s | %s | %s | %.1f MB | %s |\n", $1, $2, $3, $6, $7, $8 / 1024, $9 }'
echo "(medians of $rounds round(s); $dir/density.csv, $dir/density.svg)"
