# Shape formation, a task posed as a file (params/tasks/tower.yaml): do GP
# winners beat doing nothing?
name: tower
description: Tower formation from a row, GP against doing nothing (a task written as a file).
task: ../tasks/tower.yaml
runs: 10
seed: 2002
conditions:
  - name: GP
    primitives: ../primitives/locomotion.yaml
  - name: doing nothing
    primitives: ../primitives/nothing.yaml
claims:
  - better: GP
    than: doing nothing
    says: (ours) a task posed as a file is solvable by the GP
