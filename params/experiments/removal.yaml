# Section 5.3: removing primitives the winners do not use. The filtering
# membrane (Figure 2's "with" set) with and without HasNeighbor and
# ReadSensorNeighborDist. The paper: "a viable solution was found without
# these primitives" -- the smaller set is not worse.
name: removal
description: Filtering membrane with and without the unused neighbour sensors (Kubica and Rieffel, section 5.3).
task: ../tasks/filter.yaml
gp: ../gp/fig2.yaml
runs: 20
seed: 2002
conditions:
  - name: with the neighbour sensors
    primitives: ../primitives/membrane-shouldpass-neighbours.yaml
  - name: without the neighbour sensors
    primitives: ../primitives/membrane-shouldpass.yaml
claims:
  - not_worse: without the neighbour sensors
    than: with the neighbour sensors
    says: a viable solution was found without these primitives
  - not_worse: without the neighbour sensors
    than: with the neighbour sensors
    on: perfect
    says: a viable solution was found without these primitives
  - some: without the neighbour sensors
    on: perfect
    says: a viable solution was found without these primitives
