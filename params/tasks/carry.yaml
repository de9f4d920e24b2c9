# Written by a helper session from docs/MODEL.md "Writing a task" alone (no
# Rust read, no other task file seen), and checked with telecube task check:
# the object starts near one end of a room and must be pushed past an interior
# wall (a gap at y = 3..4) to x >= 12.
name: carry
description: push an object past an interior wall to the far end of the room
ticks: 120
trials: 4
scene:
  size: [14, 5, 3]
  walls:
    - block: {at: [7, 0, 0], size: [1, 3, 3]}
  bodies:
    - block: {at: [0, 0, 0], size: [3, 2, 1]}
  objects:
    - start: {among: [[3, 3, 0], [3, 4, 0], [4, 3, 0], [4, 4, 0]]}
cost:
  - term: object_outside
    region: {x: [12, null]}
  - term: module_distance_to_object
    weight: 0.1
  - term: extra_pieces
    weight: 2.0
