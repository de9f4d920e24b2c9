# The paper's section 5.1 set: every hardware-level primitive plus the basic
# programming primitives and the paper's constants. No hand-coded Move: the GP
# must discover motion itself (the paper's "needle in a haystack").
name: hardware
description: hardware-level primitives only (section 5.1)
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  ExtendArm, RetractArm, Connect, Disconnect, SendMessage, GetMessage,
  HasNeighbor, ReadSensorNeighborDist, ReadSensorObjectDist, ReadObjectVal,
  ReadReg, SetReg, OppDir, RandDir, GetX, GetY, GetZ]
constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
# ProgN arity drawn by the GP; program text may use up to 64.
progn_arity: [2, 4]
