# A message from one module to the face neighbour it was sent toward; it is read
# in the tick after it was sent (an element of NeighborMessages).
uint32 episode
uint64 tick
uint32 from_module
uint32 to_module
# Position among the sender's messages of the tick (the order they apply in).
uint32 seq
# The receiver's face it arrives on (0:+Z 1:-Z 2:+Y 3:-Y 4:+X 5:-X).
uint8 face
uint8 kind
float64 value
