# params/gp/sort.yaml with half again the population and twice the
# generations: sort-drop-long.yaml, after sort-drop.yaml's 30 generations of
# 100 found no sort in any condition.
population: 150
generations: 60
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
