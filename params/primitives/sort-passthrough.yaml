# Sorting membrane with the paper's evolved filter (ReadSensorShouldPass
# replaced by ReadSensorIsObject) as the macro PassThrough, in place of the
# built-in Drop: sort-neither.yaml plus the macro of membrane-drop-macro.yaml.
name: sort-passthrough
description: sorting membrane primitives with the paper's filter program as the PassThrough macro
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  Move, RetractArm, ReadObjectVal, ReadSensorObjectDist, ReadSensorIsObject,
  NormalizeDensity, ReadReg, SetReg, OppDir, RandDir,
  ReadSensorShouldPass, GetX, GetY, GetZ]
constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
progn_arity: [2, 3]
macros:
  - name: PassThrough
    description: the paper's evolved filter with ReadSensorIsObject (section 5.4)
    body: >-
      (If (ReadSensorIsObject 0.0)
          (If (If (ProgN (Move 1.0) (RetractArm 0.8))
                  (ProgN (ProgN (Move 1.0) (RetractArm 0.8)) (Move 1.0))
                  (RetractArm 0.1))
              (Move 1.0)
              (Move 0.4))
          NormalizeDensity)
