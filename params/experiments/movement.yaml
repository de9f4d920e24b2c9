# Sections 4 and 5.1-5.2: movement is a needle in a haystack. The tunnel with
# the hardware-level set (arms, latches, messages, sensors; no Move) against
# the same set with the hand-coded Move. The paper: from hardware primitives
# alone the GP did not find motion; with Move it did. "moving" counts winners
# that move some module at least one cell net in a validation trial, from the
# run itself.
name: movement
description: Tunnel with the hardware-level primitives, with and without Move (Kubica and Rieffel, sections 4, 5.1-5.2).
task: ../tasks/tunnel.yaml
gp: ../gp/fig4.yaml
generations: 50
runs: 20
seed: 2002
conditions:
  - name: hardware only
    primitives: ../primitives/hardware.yaml
  - name: hardware with Move
    primitives: ../primitives/basic-move.yaml
claims:
  - better: hardware with Move
    than: hardware only
    says: with Move the GP finds controllers that move toward the object
  - none: hardware only
    on: moving
    says: from the hardware primitives alone the GP does not find motion
  - better: hardware with Move
    than: hardware only
    on: moving
    says: with Move, motion is found
