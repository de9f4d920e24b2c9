# Filtering membrane, section 5.3's "before": the Figure 2 "with" set plus the
# two neighbour sensors the paper removed after early runs' winners did not
# use them (HasNeighbor, ReadSensorNeighborDist). params/experiments/removal.yaml
# runs it against membrane-shouldpass.yaml.
name: membrane-shouldpass-neighbours
description: filtering membrane primitives with ReadSensorShouldPass, HasNeighbor and ReadSensorNeighborDist
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  Move, RetractArm, ReadObjectVal, ReadSensorObjectDist, ReadSensorIsObject,
  NormalizeDensity, ReadReg, SetReg, OppDir, RandDir,
  ReadSensorShouldPass, HasNeighbor, ReadSensorNeighborDist]
constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
progn_arity: [2, 3]
