# A module's answer for one tick (an element of ModuleDecisions).
uint32 episode
uint64 tick
uint32 module_id
# Arms and latches after the tick (bit d: face d).
uint8 arms
uint8 latches
# The face it slid along (0..5), or -1 for no slide.
int8 moved_dir
# The object pushed ahead by the slide, or -1.
int64 pushed_object
uint8 latches_before
bool emit_positive
bool emit_negative
# The program ran out of evaluation budget.
bool exhausted
float64[] registers
# The gradient levels it started the tick with.
float64 gradient_positive
float64 gradient_negative
# The receiver of each neighbour message it sent (the messages go module to module).
uint32[] message_to
