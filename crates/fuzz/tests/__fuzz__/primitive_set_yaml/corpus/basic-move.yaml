# Section 5.2: the hardware set plus the hand-coded Move primitive, which
# replaces the long arm/latch sequence a slide needs.
name: basic-move
description: hardware-level primitives plus Move
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  ExtendArm, RetractArm, Connect, Disconnect, SendMessage, GetMessage,
  HasNeighbor, ReadSensorNeighborDist, ReadSensorObjectDist, ReadObjectVal,
  ReadReg, SetReg, OppDir, RandDir, GetX, GetY, GetZ, Move]
constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
progn_arity: [2, 4]
