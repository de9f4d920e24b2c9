# The neighbour messages a swarm process's modules sent in one tick, by sender
# id and then in each sender's order: one sample per process per tick (none when
# no module sent anything) on the shared topic /telecube/swarm/messages; each
# element says who sent it to whom.
NeighborMessage[] messages
