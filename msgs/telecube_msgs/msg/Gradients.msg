# The gradient levels of a swarm process's modules at the start of one tick, in
# module id order: one sample per process per tick on the shared topic
# /telecube/swarm/gradients (each element says which module it is).
Gradient[] levels
