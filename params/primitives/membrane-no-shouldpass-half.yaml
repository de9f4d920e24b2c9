# Figure 2 "without", plus the constant 0.5: the acceptance threshold is then
# one leaf, (LT 0.5 (ReadObjectVal d)), where with the paper's constants it
# takes (Add 0.4 0.1). One of the configurations of fig2-without.yaml.
name: membrane-no-shouldpass-half
description: filtering membrane primitives without ReadSensorShouldPass, with the constant 0.5
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  Move, RetractArm, ReadObjectVal, ReadSensorObjectDist, ReadSensorIsObject,
  NormalizeDensity, ReadReg, SetReg, OppDir, RandDir]
constants: [0.0, 0.1, 0.2, 0.4, 0.5, 0.6, 0.8, 1.0]
progn_arity: [2, 3]
