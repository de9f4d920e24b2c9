# Locomotion (a task written as a file only: no Rust for it). A 3 x 3 x 1
# block of modules on the floor of a long, low corridor must travel along +X
# and keep together. Cost: how far the swarm's centroid is short of the goal
# line x = 30 (doing nothing: 29), plus 5 per piece it has broken into
# beyond the one it started as.
name: locomotion
description: travel along +X as one piece
ticks: 40
trials: 2
physics: {registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1}
scene:
  size: [48, 3, 2]
  bodies:
    - block: {at: [0, 0, 0], size: [3, 3, 1]}
cost:
  - term: centroid_short_of
    axis: x
    at: 30.0
  - term: extra_pieces
    weight: 5.0
