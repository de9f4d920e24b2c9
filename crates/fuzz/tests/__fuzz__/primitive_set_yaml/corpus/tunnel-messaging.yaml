# Tunnel, Figure 4 condition 2: the neighbour messaging primitives only.
name: tunnel-messaging
description: tunnel primitives with SendMessage and GetMessage
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  Move, RandDir, OppDir, ReadSensorObjectDist, HasNeighbor, ReadReg, SetReg, NormalizeDensity,
  SendMessage, GetMessage]
constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
progn_arity: [2, 3]
