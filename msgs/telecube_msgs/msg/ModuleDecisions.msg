# The decisions of a swarm process's modules for one tick, in module id order:
# one sample per process per tick on the shared topic /telecube/swarm/decisions
# (each element says which module decided it).
ModuleDecision[] decisions
