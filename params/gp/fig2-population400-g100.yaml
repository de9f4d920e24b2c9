# Figure 2's settings (params/gp/fig2.yaml) with four times the population and
# twice the generations: the largest budget fig2-without.yaml tries.
population: 400
generations: 100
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
parsimony: none
trials: 8
validation_trials: 20
finalists: 10
selection_trials: 20
budget: 10000
