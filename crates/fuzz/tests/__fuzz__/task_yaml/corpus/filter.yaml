# The paper's filtering membrane (section 5.2, Figure 2).
# A porous slab of modules 8 x 8 cells and 3 layers thick, held 2 cells above
# the floor between the world's walls; every third cell of a layer is a hole
# (cell x, y, layer is a hole when (x + y + layer) % 3 == 0), offset per layer, so
# no hole runs straight through. An object rests on top, above a module.
# Even trials: value in (0.5, 1] -- accept: it must leave through the bottom
# (z < 2, it then falls to the floor). Odd trials: value in [0, 0.5) -- reject:
# it must stay on top (z >= 5). Gravity is the only thing that moves it down;
# modules can also push it sideways by moving into it.
# Cost: cells between the object and its goal region, plus 5 per extra piece
# the membrane has broken into (face adjacency).
name: filter
description: pass objects valued above 0.5 through the membrane, keep the others on top
ticks: 60
trials: 4
physics: {registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1}
scene:
  size: [8, 8, 7]           # 2 cells of gap, 3 layers, 2 of headroom
  bodies:
    - slab: {at: [0, 0, 2], size: [8, 8, 3], hole_period: 3}
  objects:
    - start: {on_top_of: {body: 0}}
      value: {even: "(0.5, 1.0]", odd: "[0.0, 0.5)"}
cost:
  - term: object_outside
    region: {even: {z: [null, 1]}, odd: {z: [5, null]}}
  - term: extra_pieces
    weight: 5.0
