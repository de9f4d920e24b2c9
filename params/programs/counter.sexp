; Counts ticks in register 0 and keeps every third tick in register 1 -- a
; program to try `telecube eval` on: memory persists from tick to tick.
; Condition (truth: a value is true when > 0): (LT (ReadReg 0.0) 3.0), the count
; below 3.
(ProgN (SetReg 0.0 (Add (ReadReg 0.0) 1.0))
       (If (LT (ReadReg 0.0) 3.0)
           (ReadReg 0.3)
           (ProgN (SetReg 0.0 0.0) (SetReg 0.3 (Add (ReadReg 0.3) 1.0)))))
