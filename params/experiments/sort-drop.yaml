# Section 5.4: a related problem's solution as a primitive. The sorting
# membrane with the built-in Drop, with the paper's filter program as the
# PassThrough macro, and with neither. The paper: with Drop the GP solves the
# sort. No GP run of the sort existed before this file.
name: sort-drop
description: Sorting membrane with Drop, with PassThrough, with neither (Kubica and Rieffel, section 5.4).
task: ../tasks/sort.yaml
gp: ../gp/sort.yaml
runs: 12
seed: 2002
conditions:
  - name: with Drop
    primitives: ../primitives/sort.yaml
  - name: with PassThrough
    primitives: ../primitives/sort-passthrough.yaml
  - name: neither
    primitives: ../primitives/sort-neither.yaml
claims:
  - better: with Drop
    than: neither
    says: with the Drop primitive the GP solves the sort
  - better: with PassThrough
    than: neither
    says: the evolved filter, encapsulated, serves the sort
