# Figure 2's settings (params/gp/fig2.yaml) with 16 trials per evaluation
# (eight to accept, eight to reject), so a threshold test that errs on a few
# objects is seen to err: one of the configurations of fig2-without.yaml.
population: 100
generations: 50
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
trials: 16
validation_trials: 20
finalists: 10
selection_trials: 20
budget: 10000
