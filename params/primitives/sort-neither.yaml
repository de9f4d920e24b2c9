# Sorting membrane without Drop or PassThrough: sort.yaml minus Drop. The GP
# must find how to take an object in and carry it to its end itself
# (params/experiments/sort-drop.yaml's "neither"; the chain's base set).
name: sort-neither
description: sorting membrane primitives without Drop
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  Move, RetractArm, ReadObjectVal, ReadSensorObjectDist, ReadSensorIsObject,
  NormalizeDensity, ReadReg, SetReg, OppDir, RandDir,
  ReadSensorShouldPass, GetX, GetY, GetZ]
constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
progn_arity: [2, 3]
