; Section 5.4: the evolved filtering-membrane program after the authors removed
; dead code. As printed it lacks one '(' before "Move 1.0" (after
; "(RetractArm 0.1))"); here it is mended so the inner If reads
; (If <if> (Move 1.0) (Move 0.4)).
; Conditions (truth: > 0) all read booleans: ReadSensorObjectShouldPass, and the
; inner Ifs the success of a RetractArm or Move (a ProgN returns its last).
(If (ReadSensorObjectShouldPass 0.0)
    (If (If (ProgN (Move 1.0) (RetractArm 0.8))
            (ProgN (ProgN (Move 1.0) (RetractArm 0.8)) (Move 1.0))
            (RetractArm 0.1))
        (Move 1.0)
        (Move 0.4))
    NormalizeDensity)
