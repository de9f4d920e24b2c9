; Tunnel reference controller without communication (condition 1 of Figure 4).
; Sweep the tunnel as tunnel-gradient.sexp does; a module that senses the object
; stops there. Nobody tells the others.
; Conditions (truth: > 0) all read booleans: (LT 0.1 (Add ...)) is "the object is
; sensed", then NormalizeDensity's and Move's success.
(If (LT 0.1 (Add (ReadSensorObjectDist 0.4) (ReadSensorObjectDist 0.6)))
    0.0
    (If (NormalizeDensity) 1.0
        (If (Move (Add 0.8 (ReadReg 0.0)))
            1.0
            (ProgN (Move (RandDir)) (SetReg 0.0 (Sub 0.2 (ReadReg 0.0)))))))
