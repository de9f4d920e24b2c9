# The paper's tunnel problem (section 5.3, Figure 4).
# A 40 x 10 x 2 world enclosed by walls; an object sits "in" one of the two long
# walls (y = -1 or y = 10) at a random x and z: modules sense it from the cell
# next to it (or two cells away), it never blocks them. Nine modules start as a
# 3 x 3 x 1 block in the corner at the origin.
# Cost: the sum over modules of the Euclidean distance (in cells) from the
# module's cell to the object's cell at the end of the run. Doing nothing costs
# about 9 x 20 on average; nine modules packed around the object about 15.
name: tunnel
description: find the object in a long wall and gather around it
ticks: 150          # ticks per trial
trials: 4           # trials per fitness evaluation (seeds derive from the evaluation seed)
physics:
  registers: 4          # per-module memory, zero at start
  message_types: 2      # SendMessage/GetMessage type argument decodes over this many
  sensor_range: 2       # cells along a face that sensors and messages reach
  gradient_decay: 0.1   # strength lost per hop; a source emits 1.0
  gradient_range: 5     # a gradient hop reaches modules up to 5 cells away (each axis)
scene:
  size: [40, 10, 2]
  bodies:
    - block: {at: [0, 0, 0], size: [3, 3, 1]}
  objects:
    - start: {in_wall: {axis: y}}   # x, then z, then the side (y = -1 or y = 10)
      value: 1.0
cost:
  - term: module_distance_to_object
