# A module's gradient levels at the start of a tick (a source emits 1.0; each hop
# loses the task's gradient_decay). An element of Gradients.
uint32 episode
uint64 tick
uint32 module_id
int32[3] cell
float64 positive
float64 negative
# Whether the module emits during this tick (its level at the start of the next
# is then 1.0): with the levels, what any process needs to relay the gradient.
bool emits_positive
bool emits_negative
