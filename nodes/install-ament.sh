#!/usr/bin/env bash
# Installs the node suite into an ament-style prefix, so `ros2 run telecube_nodes
# lattice_world` and `ros2 launch telecube_nodes tunnel.launch.py` find it once
# the prefix is sourced (or on AMENT_PREFIX_PATH):
#
#   PREFIX/lib/telecube_nodes/{lattice_world,module_swarm,gp_node,evaluator}
#   PREFIX/share/ament_index/resource_index/packages/telecube_nodes
#   PREFIX/share/telecube_nodes/{package.xml,launch/*.launch.py,launch_lib/telecube_demo.py,params/...}
#   PREFIX/share/telecube_nodes/local_setup.sh   (adds PREFIX to AMENT_PREFIX_PATH)
#
# usage: nodes/install-ament.sh PREFIX [--no-build] [--bin-dir DIR]
# Into a colcon workspace, next to telecube_msgs built there (from the workspace):
#   colcon build --packages-select telecube_msgs && path/to/telecube/nodes/install-ament.sh install/telecube_nodes
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: nodes/install-ament.sh PREFIX [--no-build] [--bin-dir DIR]" >&2; exit 2; }
# Paths given are relative to where the script is called from.
mkdir -p "$1"
prefix=$(cd "$1" && pwd); shift
repo=$(cd "$(dirname "$0")/.." && pwd)
build=1
bin_dir=$repo/target/release
while [ $# -gt 0 ]; do
  case $1 in
    --no-build) build=0 ;;
    --bin-dir) bin_dir=$(cd "$2" && pwd); shift ;;
    *) echo "install-ament.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
cd "$repo"
if [ $build = 1 ]; then
  patches/apply && cargo build --release --locked -p telecube_nodes
fi
package=telecube_nodes
mkdir -p "$prefix/lib/$package" "$prefix/share/ament_index/resource_index/packages" \
  "$prefix/share/$package/launch" "$prefix/share/$package/launch_lib"
for exe in lattice_world module_swarm gp_node evaluator; do
  install -m 755 "$bin_dir/$exe" "$prefix/lib/$package/$exe"
done
: >"$prefix/share/ament_index/resource_index/packages/$package"
install -m 644 nodes/package.xml "$prefix/share/$package/package.xml"
# Only launch files in launch/ (ros2 launch offers whatever is there); their
# shared module beside it.
rm -rf "$prefix/share/$package/launch" && mkdir "$prefix/share/$package/launch"
install -m 644 launch_py/*.launch.py "$prefix/share/$package/launch/"
install -m 644 launch_py/telecube_demo.py "$prefix/share/$package/launch_lib/"
rm -rf "$prefix/share/$package/params"
cp -r params "$prefix/share/$package/params"
cat >"$prefix/share/$package/local_setup.sh" <<EOT
# Puts $prefix on AMENT_PREFIX_PATH (what colcon's local_setup does for a package).
export AMENT_PREFIX_PATH="$prefix\${AMENT_PREFIX_PATH:+:\$AMENT_PREFIX_PATH}"
EOT
echo "installed $package into $prefix (source $prefix/share/$package/local_setup.sh)"
