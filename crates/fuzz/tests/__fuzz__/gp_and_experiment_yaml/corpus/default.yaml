# Default GP settings (telecube evolve --gp params/gp/default.yaml).
# Rates are probabilities per offspring; what is left is reproduction.
population: 100
generations: 50
tournament: 4              # entrants per tournament
elitism: 2                 # best individuals copied unchanged
crossover_rate: 0.8        # subtree crossover
subtree_mutation_rate: 0.1 # a random subtree replaced by a freshly grown one
point_mutation_rate: 0.05  # nodes swapped for others of the same arity
point_mutation_per_node: 0.1
internal_point_bias: 0.9   # Koza: crossover points are internal nodes 90% of the time
init_depth: [2, 6]         # ramped half-and-half
max_depth: 17              # Koza's limit
max_nodes: 500
mutation_depth: 4
parsimony: lexicographic   # none | lexicographic (ties go to the smaller tree)
trials: null               # null: the task's trials per evaluation
validation_trials: 20      # fresh trials the winner is scored on at the end
finalists: 10              # the last generation's best 10 re-evaluated to pick the winner
selection_trials: 20       # fresh trials they are re-evaluated on (not the validation's)
budget: 10000              # node evaluations per module per tick
