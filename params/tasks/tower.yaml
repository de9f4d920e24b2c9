# Shape formation (a task written as a file only). Six modules start as a
# row on the floor of a vertical slice of the world (one cell deep, so the
# slice's sides support every slide) and must stack into a tower six cells
# high at its right end, x = 5. Cost: target cells without a module plus modules outside
# the target (doing nothing: 5 + 5 = 10).
name: tower
description: gather a row of modules into a tower
ticks: 40
trials: 2
physics: {registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1}
scene:
  size: [8, 1, 6]
  bodies:
    - block: {at: [0, 0, 0], size: [6, 1, 1]}
cost:
  - term: empty_target_cells
    target: &tower {picture: {at: [5, 0, 0], rows: ["#", "#", "#", "#", "#", "#"]}}
  - term: modules_outside_target
    target: *tower
  - term: modules_distance_to_target
    target: *tower
    weight: 0.1
