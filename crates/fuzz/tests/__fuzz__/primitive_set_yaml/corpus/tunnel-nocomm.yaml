# Tunnel, Figure 4 condition 1: no communication primitives.
name: tunnel-nocomm
description: tunnel primitives without communication
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  Move, RandDir, OppDir, ReadSensorObjectDist, HasNeighbor, ReadReg, SetReg, NormalizeDensity]
constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
progn_arity: [2, 3]
