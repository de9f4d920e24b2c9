# Section 5.4 again, with three times sort-drop.yaml's budget per run
# (population 150, 60 generations), Drop against neither: written after
# sort-drop.yaml found no sort in any condition (docs/EVOLUTION.md).
name: sort-drop-long
description: Sorting membrane with Drop and without, a larger budget (Kubica and Rieffel, section 5.4).
task: ../tasks/sort.yaml
gp: ../gp/sort-long.yaml
runs: 6
seed: 2002
conditions:
  - name: with Drop
    primitives: ../primitives/sort.yaml
  - name: neither
    primitives: ../primitives/sort-neither.yaml
claims:
  - better: with Drop
    than: neither
    says: with the Drop primitive the GP solves the sort
