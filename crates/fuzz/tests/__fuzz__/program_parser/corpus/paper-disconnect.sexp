; Section 5.2: disconnect from the four neighbours perpendicular to the X axis
; (the part of a slide along X that the Move primitive now hides).
(ProgN (ProgN (Disconnect 0.0) (RetractArm 0.0))
       (ProgN (Disconnect 0.2) (RetractArm 0.2))
       (ProgN (Disconnect 0.4) (RetractArm 0.4))
       (ProgN (Disconnect 0.6) (RetractArm 0.6)))
