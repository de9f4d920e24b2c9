# An object: a body with a value attribute that gravity pulls down.
int32[3] cell
float64 value
# True for an object "in" a wall (the tunnel's): sensed, never blocks or falls.
bool embedded
