; Tunnel reference controller with positive gradients (condition 3 of Figure 4).
; A module that senses the object in either long wall stays and calls the
; others with a positive gradient; a module that senses a stronger gradient
; nearby moves toward it; otherwise modules spread out (NormalizeDensity) and
; sweep the tunnel along X, register 0 holding the heading (0: +X, 0.2: -X),
; turning and sidestepping at random when blocked.
; Conditions (truth: > 0) all read booleans: (LT 0.1 (Add ...)) is "the object is
; sensed in either long wall" (nearness 1.0 or 0.5), then HandleGradient's,
; NormalizeDensity's and Move's success.
(If (LT 0.1 (Add (ReadSensorObjectDist 0.4) (ReadSensorObjectDist 0.6)))
    (SendPositiveGradient)
    (If (HandleGradient) 1.0
        (If (NormalizeDensity) 1.0
            (If (Move (Add 0.8 (ReadReg 0.0)))
                1.0
                (ProgN (Move (RandDir)) (SetReg 0.0 (Sub 0.2 (ReadReg 0.0))))))))
