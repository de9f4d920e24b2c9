#!/usr/bin/env bash
# One `colcon build`, as a ROS 2 user does it: the repository cloned into
# ws/clone/src/telecube holds exactly three packages for colcon, and `colcon
# build` of them builds telecube_patches (patches/apply), telecube_msgs
# (rosidl) and telecube_nodes (ament_cargo: colcon-ros-cargo,
# cargo-ament-build), then from install/setup.bash only:
#   - ament_index finds both packages, and each executable where `ros2 run
#     telecube_nodes <exe>` looks (lib/telecube_nodes/);
#   - `ros2 launch telecube_nodes tunnel.launch.py` resolves (launch_check.py
#     reads it from the install as ros2 launch would, every node's
#     executable in the install);
#   - the world and the swarm, started from the install in an empty directory
#     with the installed params file, run an episode over DDS (inside a
#     private network namespace, nodes/netns-run).
# usage: tests/colcon/build.sh [--checks-only]
# The build is of the packages where they stand in this tree, into the
# tree's own target/ (ws/build/telecube_nodes is a link to it) with the
# test build's feature (security): cargo then reuses what `cargo test
# --release` built (the features of the workspace's dependencies are
# unified by crates/workspace-hack, cargo-hakari), instead of building the
# nodes a second time from a copy.
# Needs the interop venv (tests/interop/setup.sh: colcon and its extensions,
# rclpy and the rosidl generators from PyPI). Run by .ci/test after the cargo
# tests; by hand: tests/colcon/build.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
venv=$root/target/interop/venv
python=$venv/bin/python
[ -x "$venv/bin/colcon" ] || { echo "tests/colcon/build.sh: no colcon in $venv (run tests/interop/setup.sh)" >&2; exit 1; }
ws=$root/target/colcon_ws
export PATH=$venv/bin:$PATH
if [ "${1:-}" != --checks-only ]; then # --checks-only: check the last build again
  rm -rf "$ws"
  mkdir -p "$ws/clone/src/telecube" "$ws/build"
  # The repository as a clone has it: tracked files and new ones, links kept.
  git ls-files -co --exclude-standard -z | xargs -0 cp -P --parents -t "$ws/clone/src/telecube"
  found=$(cd "$ws/clone" && colcon list --names-only | sort | tr '\n' ' ')
  echo "a clone in src/ holds: $found"
  [ "$found" = "telecube_msgs telecube_nodes telecube_patches " ] \
    || { echo "tests/colcon/build.sh: colcon finds other packages than the three in a clone" >&2; exit 1; }
  ln -s "$root/target" "$ws/build/telecube_nodes"
  cd "$ws"
  echo "== colcon build (log: $ws/log/latest_build)"
  # (colcon's environment sets PKG_CONFIG_PATH, which openssl-sys's build
  # script watches unless OpenSSL is named: .ci/test names it.)
  AMENT_PREFIX_PATH=$venv CMAKE_PREFIX_PATH=$venv colcon build \
    --paths "$root/patches" "$root/msgs/telecube_msgs" "$root/nodes" --cargo-args --features security \
    --cmake-args -DPython3_EXECUTABLE="$python" -DBUILD_TESTING=OFF >colcon.out 2>&1 \
    || { tail -n 60 colcon.out; echo "tests/colcon/build.sh: colcon build failed" >&2; exit 1; }
  grep -E "^Summary|^Finished" colcon.out
fi
cd "$ws"
built=$(find install -mindepth 1 -maxdepth 1 -type d -printf '%f ' | tr ' ' '\n' | sort | tr '\n' ' ')
echo "built: $built"
[ "$built" = "telecube_msgs telecube_nodes telecube_patches " ] \
  || { echo "tests/colcon/build.sh: colcon built other packages than the three" >&2; exit 1; }

# Everything below sees only what install/setup.bash gives (and the venv's python).
in_install() {
  env -i HOME="$HOME" PATH="$venv/bin:/usr/bin:/bin" PYTHONDONTWRITEBYTECODE=1 bash -c ". '$ws/install/setup.bash' && $1"
}
echo "== from install/setup.bash"
in_install "\"$python\" -c '
from ament_index_python.packages import get_package_prefix, get_package_share_directory
import os, sys
prefix = get_package_prefix(\"telecube_nodes\")
assert prefix == \"$ws/install/telecube_nodes\", prefix
assert get_package_prefix(\"telecube_msgs\") == \"$ws/install/telecube_msgs\"
for exe in (\"lattice_world\", \"module_swarm\", \"gp_node\", \"evaluator\"):
    path = os.path.join(prefix, \"lib\", \"telecube_nodes\", exe)
    assert os.access(path, os.X_OK), path
share = get_package_share_directory(\"telecube_nodes\")
assert sorted(f for f in os.listdir(os.path.join(share, \"launch\")) if f != \"__pycache__\") == [\"evaluator.launch.py\", \"filter.launch.py\", \"sort.launch.py\", \"tunnel.launch.py\"]
assert os.path.isfile(os.path.join(share, \"launch_lib\", \"telecube_demo.py\"))
assert os.path.isfile(os.path.join(share, \"params\", \"nodes\", \"tunnel.yaml\"))
import telecube_msgs.msg
print(\"packages, executables, launch files and params found:\", prefix)
'"
share=$ws/install/telecube_nodes/share/telecube_nodes
in_install "\"$python\" '$root/tests/interop/launch_check.py' '$share/launch/tunnel.launch.py' generations:=1" >launched.jsonl
"$python" -c '
import json, sys
world = sys.argv[1] + "/install/telecube_nodes/lib/telecube_nodes/lattice_world"
assert any(world in json.dumps(json.loads(l)) for l in open("launched.jsonl")), "no " + world
' "$ws" || { cat launched.jsonl; echo "tests/colcon/build.sh: tunnel.launch.py does not start the installed world" >&2; exit 1; }
echo "tunnel.launch.py from the install: $(wc -l <launched.jsonl) nodes"

echo "== the installed world and swarm, one episode over DDS"
mkdir -p "$ws/empty"
cat >"$ws/run.sh" <<RUN
set -eo pipefail # not -u: colcon's setup.bash reads unset variables
cd "$ws/empty"
. "$ws/install/setup.bash"
lib=$ws/install/telecube_nodes/lib/telecube_nodes
"\$lib/module_swarm" --ros-args --params-file "$share/params/nodes/tunnel.yaml" -p program:="(Move 0.8)" >swarm.log 2>&1 &
swarm=\$!
rm -f world.jsonl
"\$lib/lattice_world" --ros-args --params-file "$share/params/nodes/tunnel.yaml" -p episodes:=1 -p ticks:=30 -p tick_rate:=0.0 \
  -p report_file:=world.jsonl
kill \$swarm
RUN
out=$(env -i HOME="$HOME" PATH="$venv/bin:/usr/bin:/bin" "$root/nodes/netns-run" bash "$ws/run.sh")
# The world's episode record (report_file), not its console line.
episode=$("$root/nodes/records.py" "$ws/empty/world.jsonl" episode || true)
"$python" -c '
import json, sys
e = json.loads(sys.argv[1] or "{}")
assert (e.get("trial"), e.get("seed"), e.get("ticks"), e.get("missed")) == (0, 1, 30, 0), e
print("trial 0 (seed 1): cost %.3f after 30 ticks, 0 missed decisions" % e["cost"])
' "$episode" || { echo "$out"; echo "tests/colcon/build.sh: the installed nodes did not run an episode" >&2; exit 1; }
echo "tests/colcon/build.sh: ok"
