# Moving and sensing neighbours and position: for the tasks written as files
# (locomotion, tower). No objects, messages or gradients in them.
name: locomotion
description: Move, position and neighbour sensing
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  Move, RandDir, OppDir, GetX, GetY, GetZ,
  HasNeighbor, ReadSensorNeighborDist, ReadReg, SetReg]
constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
progn_arity: [2, 3]
