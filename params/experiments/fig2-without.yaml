# Figure 2's text: "while the system could solve the problem without the
# primitive", the GP "had to create a subtree testing for the acceptance
# criterion", (LT (Add 0.4 0.1) (ReadObjectVal d)). Our Figure 2 "without"
# runs never build it. What does it take? Four configurations of the
# "without" set (and a fifth, below), ten runs each: Figure 2's settings; the constant 0.5 in the
# set (the threshold as one leaf); three times the population; twice the
# trials per evaluation. (Ephemeral random constants with constant mutation
# are not in the engine; see docs/EVOLUTION.md.)
name: fig2-without
description: Filtering membrane without ReadSensorShouldPass, four configurations (Kubica and Rieffel, Figure 2's text).
task: ../tasks/filter.yaml
gp: ../gp/fig2.yaml
runs: 10
seed: 2002
conditions:
  - name: as Figure 2
    primitives: ../primitives/membrane-no-shouldpass.yaml
  - name: with the constant 0.5
    primitives: ../primitives/membrane-no-shouldpass-half.yaml
  - name: population 300
    primitives: ../primitives/membrane-no-shouldpass.yaml
    gp: ../gp/fig2-population300.yaml
  - name: 16 trials
    primitives: ../primitives/membrane-no-shouldpass.yaml
    gp: ../gp/fig2-trials16.yaml
  # Added after the four above ran (none found a perfect filter): eight
  # times their budget, on the same runs' seeds scheme; the others' results
  # are unchanged by it (a condition's seeds depend on its place only).
  - name: population 400 for 100 generations
    primitives: ../primitives/membrane-no-shouldpass.yaml
    gp: ../gp/fig2-population400-g100.yaml
claims:
  - some: as Figure 2
    on: perfect
    says: the system could solve the problem without the primitive
  - some: with the constant 0.5
    on: perfect
    says: the system could solve the problem without the primitive
  - some: population 300
    on: perfect
    says: the system could solve the problem without the primitive
  - some: 16 trials
    on: perfect
    says: the system could solve the problem without the primitive
  - some: population 400 for 100 generations
    on: perfect
    says: the system could solve the problem without the primitive
  - better: with the constant 0.5
    than: as Figure 2
    says: (ours) the threshold as a leaf makes the acceptance test reachable
