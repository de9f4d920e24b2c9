# GP settings of the sorting-membrane experiments (sort-drop.yaml, the chain):
# Figure 2's settings (no parsimony, 8 trials: four high, four low values)
# with fewer generations, as a sort trial is 80 ticks of 128 modules.
population: 100
generations: 30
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
