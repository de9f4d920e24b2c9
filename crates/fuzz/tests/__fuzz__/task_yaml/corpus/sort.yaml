# The paper's binary sorting membrane (section 3): the filter's membrane, but
# every object must be accepted and moved toward the +X end (value above 0.5)
# or the -X end (value below 0.5). Even trials carry a high value, odd a low one.
# Cost: |x - goal x| of the object, plus 1 while it is still on top, plus
# 5 per extra piece of membrane.
name: sort
description: accept every object and move it to the end its value selects
ticks: 80
trials: 4
physics: {registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1}
scene:
  size: [8, 8, 7]
  bodies:
    - slab: {at: [0, 0, 2], size: [8, 8, 3], hole_period: 3}
  objects:
    - start: {on_top_of: {body: 0}}
      value: {even: "(0.5, 1.0]", odd: "[0.0, 0.5)"}
cost:
  - term: object_outside
    region: {even: {x: [7, 7]}, odd: {x: [0, 0]}}
  - term: object_in_region       # still on top
    region: {z: [5, null]}
  - term: extra_pieces
    weight: 5.0
