# The paper's future work as a tool, on the paper's own chain (section 5.4):
# evolve the filter (with ReadSensorShouldPass), promote automatically the
# subtree its winners rely on most (simplified, ranked by what removing it
# costs them on fresh trials) to a macro, then evolve the sort with it,
# against the sort with the hand-made Drop and with neither. One command:
#   telecube experiment params/experiments/chain-filter-to-sort.yaml
# The promoted set is written to out/chain-filter-to-sort/sort-with-the-promoted-primitive/promoted.yaml.
name: chain-filter-to-sort
description: Filter evolved, its winners' most relied-on subtree promoted, the sort evolved with it (Kubica and Rieffel, section 5.4, automated).
task: ../tasks/sort.yaml
gp: ../gp/sort.yaml
runs: 12
seed: 2002
conditions:
  - name: filter with ReadSensorShouldPass
    task: ../tasks/filter.yaml
    gp: ../gp/fig2.yaml
    primitives: ../primitives/membrane-shouldpass.yaml
  - name: sort with the promoted primitive
    primitives: ../primitives/sort-neither.yaml
    promote:
      from: filter with ReadSensorShouldPass
      name: Promoted
      min_size: 3
      max_size: 16
      trials: 20
  - name: sort with Drop
    primitives: ../primitives/sort.yaml
  - name: sort with neither
    primitives: ../primitives/sort-neither.yaml
claims:
  - better: sort with the promoted primitive
    than: sort with neither
    says: a related problem's solution, as a primitive, lets the GP solve the sort
  - better: sort with Drop
    than: sort with neither
    says: with the Drop primitive the GP solves the sort
  - not_worse: sort with the promoted primitive
    than: sort with Drop
    says: (ours) the automatic promotion serves as well as the hand-made Drop
