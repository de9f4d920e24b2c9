"""Filtering membrane: let objects of value above 0.5 through the porous slab, keep the others on top.

The filter demo: the world (lattice_world), the module swarm (module_swarm, one
tokio task per module) and the GP node (gp_node) breeding controllers; the swarm
deploys each new winner (follow_winners). Every parameter is in
params/nodes/filter.yaml.

    ros2 launch telecube_nodes filter.launch.py      # after colcon build (or nodes/install-ament.sh)
    ros2 launch telecube_nodes filter.launch.py --show-args   # namespace, seed, generations, record ...
"""
import os
import sys

# The launch files' shared part: beside them in the repository, in
# share/telecube_nodes/launch_lib/ when installed (only launch files in launch/).
here = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [here, os.path.join(here, "..", "launch_lib")]
from telecube_demo import demo  # noqa: E402


def generate_launch_description():
    return demo("filter")
