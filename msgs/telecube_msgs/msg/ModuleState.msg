# One module. Inside WorldState: at the end of tick `tick - 1`, after the world's
# arbitration. On mNNN/state: as the module decided tick `tick` (its cell at the
# start of the tick; arms, latches and registers after its decision).
uint64 tick
uint32 id
# Lattice cell (x, y, z); Z is up.
int32[3] cell
# Bit d set: arm on face d extended (0:+Z 1:-Z 2:+Y 3:-Y 4:+X 5:-X).
uint8 arms
# Bit d set: latch on face d engaged.
uint8 latches
float64[] registers
float64 gradient_positive
float64 gradient_negative
