# Tunnel, Figure 4 condition 3: the positive-gradient primitives only
# (SendPositiveGradient and HandleGradient).
name: tunnel-gradient
description: tunnel primitives with positive gradients
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  Move, RandDir, OppDir, ReadSensorObjectDist, HasNeighbor, ReadReg, SetReg, NormalizeDensity,
  SendPositiveGradient, HandleGradient]
constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
progn_arity: [2, 3]
