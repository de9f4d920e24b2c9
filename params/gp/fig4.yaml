# GP settings of our Figure 4 reproduction (tunnel, three communication conditions).
# The paper does not give its population or trial count. Population 160: the
# whole experiment takes 1,647 s on 2 cores (docs/EVOLUTION.md; population 120
# against 160 on earlier builds: docs/journal/earlier.md).
population: 160
generations: 150
tournament: 4
elitism: 2
crossover_rate: 0.8
subtree_mutation_rate: 0.1
point_mutation_rate: 0.05
point_mutation_per_node: 0.1
internal_point_bias: 0.9
init_depth: [2, 6]
max_depth: 12              # tighter than Koza's 17: evolved tunnel programs bloat
max_nodes: 100             # keeps bloat (and evaluation time) in check
mutation_depth: 4
parsimony: none             # see params/gp/fig2.yaml: with truth at > 0, ties broken by size
                            # pushed runs toward small programs; max_nodes bounds bloat
trials: 3                  # trials per evaluation, shared by the whole generation
validation_trials: 40
finalists: 10              # the last generation's best 10 re-evaluated to pick the winner
selection_trials: 20       # fresh trials they are re-evaluated on (not the validation's)
budget: 10000
