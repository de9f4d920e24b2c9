# The paper's section 5.4 move, as data: the evolved filter program (mended and
# with ReadSensorShouldPass replaced by ReadSensorIsObject) promoted to a named
# macro, PassThrough, for later membrane problems. The built-in Drop primitive
# is a hand-coded primitive in its spirit (not a transcription); this set shows how a user encapsulates a subtree.
name: membrane-drop-macro
description: sorting membrane primitives with the evolved filter promoted to a macro
primitives: [If, ProgN, Add, Sub, LT, And, Not,
  Move, RetractArm, ReadObjectVal, ReadSensorObjectDist, ReadSensorIsObject,
  NormalizeDensity, ReadReg, SetReg, OppDir, RandDir,
  ReadSensorShouldPass]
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
