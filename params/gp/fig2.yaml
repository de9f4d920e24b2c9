# GP settings of our Figure 2 reproduction (filtering membrane, with and without
# ReadSensorShouldPass). Membrane trials are 128 modules x 60 ticks, 14 times
# the tunnel's work, hence the smaller population.
population: 200
generations: 80
tournament: 4
elitism: 2
crossover_rate: 0.8
subtree_mutation_rate: 0.1
point_mutation_rate: 0.05
point_mutation_per_node: 0.1
internal_point_bias: 0.9
init_depth: [2, 6]
max_depth: 17
max_nodes: 200
mutation_depth: 4
parsimony: lexicographic
trials: 4                  # two accept and two reject trials
validation_trials: 20
budget: 10000
