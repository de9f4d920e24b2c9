# A GP winner, for deployment (published transient-local).
# Program text, as `telecube check` reads it.
string program
# Cost on the generation's trials, and on fresh validation trials (NaN for the
# winners published during the run; only the final one is validated).
float64 cost
float64 validation_cost
uint32 generation
string primitive_set
string task
uint64 seed
