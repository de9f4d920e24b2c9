# What the world tells one module at the start of a tick, besides the bodies
# (which WorldBodies carries once for all modules): one element of
# WorldBodies' views (each swarm process picks its modules' by module_id).
uint32 episode
uint64 tick
uint32 module_id
int32[3] cell
# Bit d set: arm (latch) on face d (0:+Z 1:-Z 2:+Y 3:-Y 4:+X 5:-X).
uint8 arms
uint8 latches
# Who sent this module the neighbour messages of last tick that the world
# accepted (their senders answered in time): one entry per message. The module
# waits for these and reads only these.
uint32[] message_from
