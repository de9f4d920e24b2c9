# The paper's Figure 2: the filtering membrane with and without the
# ReadSensorShouldPass primitive (which encapsulates "value above 0.5").
name: fig2-filter
description: Filtering membrane with and without ReadSensorShouldPass (Kubica and Rieffel, Figure 2).
task: ../tasks/filter.yaml
gp: ../gp/fig2.yaml
runs: 20
seed: 2002
conditions:
  - name: with ReadSensorShouldPass
    primitives: ../primitives/membrane-shouldpass.yaml
  - name: without ReadSensorShouldPass
    primitives: ../primitives/membrane-no-shouldpass.yaml
