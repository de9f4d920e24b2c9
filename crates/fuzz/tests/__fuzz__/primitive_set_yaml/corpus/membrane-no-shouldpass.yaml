# Filtering membrane, Figure 2 "without": the GP must build the acceptance test
# (LT 0.5 (ReadObjectVal d)) itself.
name: membrane-no-shouldpass
description: filtering membrane primitives without ReadSensorShouldPass
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  Move, RetractArm, ReadObjectVal, ReadSensorObjectDist, ReadSensorIsObject,
  NormalizeDensity, ReadReg, SetReg, OppDir, RandDir]
constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
progn_arity: [2, 3]
