# Locomotion, a task posed as a file (params/tasks/locomotion.yaml): do GP
# winners beat doing nothing? The baseline condition's set makes only
# programs that do nothing.
name: locomotion
description: Locomotion along +X, GP against doing nothing (a task written as a file).
task: ../tasks/locomotion.yaml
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
