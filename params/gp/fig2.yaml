# GP settings of our Figure 2 reproduction (filtering membrane, with and without
# ReadSensorShouldPass). A membrane trial is 128 modules x 60 ticks, six times a
# tunnel trial; 2 x 20 runs of these settings fit in 10 minutes on 2 cores.
# Eight trials per evaluation: with four, selection mostly rewarded luck.
# No parsimony pressure: with the truth rule "> 0" almost every random
# condition is true, so most random programs move and break the membrane, and
# doing nothing (cost 2.0) ties with most of the rest; lexicographic parsimony
# then broke every tie toward the smallest program, and by generation 5 the
# population was constants (mean size 4-9 nodes): no Move or sensor left to
# build a filter from (20 + 20 runs: 0 perfect winners in either condition).
# max_nodes and max_depth bound bloat instead (docs/EVOLUTION.md).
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
trials: 8                  # four accept and four reject trials
validation_trials: 20
finalists: 10              # the last generation's best 10 re-evaluated to pick the winner
selection_trials: 20       # fresh trials they are re-evaluated on (not the validation's)
budget: 10000
