# Filtering membrane, Figure 2 "with": ReadSensorShouldPass encapsulates the
# acceptance criterion (value above 0.5). HasNeighbor and ReadSensorNeighborDist
# are left out, as the paper removed them after early runs did not use them.
name: membrane-shouldpass
description: filtering membrane primitives with ReadSensorShouldPass
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  Move, RetractArm, ReadObjectVal, ReadSensorObjectDist, ReadSensorIsObject,
  NormalizeDensity, ReadReg, SetReg, OppDir, RandDir,
  ReadSensorShouldPass]
constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
progn_arity: [2, 3]
