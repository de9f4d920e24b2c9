"""Sorting membrane: carry objects across the slab to the +X end (value above 0.5) or the -X end.

The sort demo: the world (lattice_world), the module swarm (module_swarm, one
tokio task per module) and the GP node (gp_node) breeding controllers; the swarm
deploys each new winner (follow_winners). Every parameter is in
params/nodes/sort.yaml.

    ros2 launch telecube_nodes sort.launch.py      # after nodes/install-ament.sh
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from telecube_demo import demo  # noqa: E402  (the launch files' shared part, beside them)


def generate_launch_description():
    return demo("sort")
