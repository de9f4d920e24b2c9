# The paper's Figure 4: the tunnel problem run 24 times in each of three
# conditions -- no communication primitives, the messaging primitives only, the
# positive-gradient primitives only -- for 150 generations; the average best
# cost per generation is plotted. Paths are relative to this file.
name: fig4-tunnel
description: Tunnel with three sets of communication primitives (Kubica and Rieffel, Figure 4).
task: ../tasks/tunnel.yaml
gp: ../gp/fig4.yaml
runs: 24
seed: 2002
conditions:
  - name: no communication
    primitives: ../primitives/tunnel-nocomm.yaml
  - name: messaging
    primitives: ../primitives/tunnel-messaging.yaml
  - name: positive gradients
    primitives: ../primitives/tunnel-gradient.yaml
