# The paper's binary sorting membrane (section 3): the filter's membrane, but
# every object must be accepted and moved toward the +X end (value above 0.5)
# or the -X end (value below 0.5). Even trials carry a high value, odd a low one.
# Cost: |x - goal x| of the object, plus 1 while it is still on top, plus
# break_penalty per extra piece of membrane.
name: sort
description: accept every object and move it to the end its value selects
ticks: 80
trials: 4
physics: {registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1}
task:
  kind: sort
  width: 8
  depth: 8
  layers: 3
  gap: 2
  headroom: 2
  hole_period: 3
  break_penalty: 5.0
