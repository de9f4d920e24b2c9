# The whole world at the end of a tick.
uint64 tick
string task
int32[3] size
ModuleState[] modules
ObjectState[] objects
# Cost of this state against the trial's goal (lower is better).
float64 cost
# Wall cells inside the bounds (x, y, z of each in turn; the bounds are always wall).
int32[] walls
