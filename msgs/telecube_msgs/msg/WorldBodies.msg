# Everything the swarm needs for one tick, once for all modules (shared topic
# /telecube/world/bodies): every body of the world at the start of the tick,
# which each swarm process indexes once, read-only, for all its modules
# (telecube_world::SharedStart; no view is cut per module: each module senses
# through that index what the in-process world shows it), and each module's
# own part of its view (views).
# docs/TICK.md tells the tick.
# Changes with every episode (a reset, or the next trial): a module starts afresh.
uint32 episode
# The trial's seed: each module derives its random stream from it and its id.
uint64 seed
uint64 tick
# World bounds (x, y, z); everything outside is wall.
int32[3] size
# The physics the program runs under.
uint32 registers
uint32 message_types
int32 sensor_range
int32 gradient_range
float64 gradient_decay
# Every non-empty cell: body i sits at body_cells[3i..3i+3], is of body_kinds[i]
# and has id body_ids[i]; objects also carry their value (0 for other bodies).
uint8 WALL=1
uint8 MODULE=2
uint8 OBJECT=3
uint8 EMBEDDED_OBJECT=4
int32[] body_cells
uint8[] body_kinds
uint32[] body_ids
float64[] body_values
# Modules that missed last tick's deadline: do not wait for their gradients.
uint32[] silent
# Each module's own part of its view, in module id order.
ModuleView[] views
