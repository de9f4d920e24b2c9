# Statistics of one GP generation (the fields of stats.csv).
uint32 generation
float64 best
float64 mean
float64 median
float64 worst
uint32 best_size
uint32 best_depth
float64 mean_size
float64 diversity
float64 evaluations_per_second
float64 module_ticks_per_second
