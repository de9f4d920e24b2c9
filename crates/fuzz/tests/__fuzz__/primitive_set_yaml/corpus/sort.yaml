# Binary sorting membrane: accept every object (Drop) and move it toward the
# end its value selects. GetX, GetY, GetZ (hardware-level position sensing)
# let a module tell the top layer from the inside of the membrane.
name: sort
description: sorting membrane primitives with Drop
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  Move, RetractArm, ReadObjectVal, ReadSensorObjectDist, ReadSensorIsObject,
  NormalizeDensity, ReadReg, SetReg, OppDir, RandDir,
  ReadSensorShouldPass, Drop, GetX, GetY, GetZ]
constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
progn_arity: [2, 3]
