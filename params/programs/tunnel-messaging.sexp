; Tunnel reference controller with neighbour messages (Figure 4, condition 2).
; A module that senses the object (in the +Y or -Y wall) tells its neighbours
; on +X and -X (message type 0, value 1.0) and stays. A module that heard it
; last tick from +X (-X) passes it on the other way and steps toward it.
; Otherwise it spreads out and sweeps the tunnel as tunnel-nocomm.sexp does.
; Conditions (truth: > 0) all read booleans: (LT 0.1 (Add ...)) is "the object is
; sensed"; (LT 0.5 (GetMessage d 0.0)) is "a 1.0 arrived from d" (no message
; reads 0.0); then NormalizeDensity's and Move's success.
(If (LT 0.1 (Add (ReadSensorObjectDist 0.4) (ReadSensorObjectDist 0.6)))
    (ProgN (SendMessage 0.8 0.0 1.0) (SendMessage 1.0 0.0 1.0))
    (If (LT 0.5 (GetMessage 0.8 0.0))
        (ProgN (SendMessage 1.0 0.0 1.0) (Move 0.8))
        (If (LT 0.5 (GetMessage 1.0 0.0))
            (ProgN (SendMessage 0.8 0.0 1.0) (Move 1.0))
            (If (NormalizeDensity) 1.0
                (If (Move (Add 0.8 (ReadReg 0.0)))
                    1.0
                    (ProgN (Move (RandDir)) (SetReg 0.0 (Sub 0.2 (ReadReg 0.0)))))))))
