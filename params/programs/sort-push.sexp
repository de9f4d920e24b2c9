; Sorting-membrane reference controller (a conveyor).
; A module with an object resting on it steps out from under it, away from the
; object's goal end (-X for a high value, +X for a low one; else sideways), so
; the object falls into the layer and the module is behind it; a module with
; the object beside it pushes it toward its end (a move into an object's cell
; pushes it when the cell beyond is free), and a module in its way steps aside.
(If (ReadSensorIsObject 0.4)
    (If (ReadSensorShouldPass 0.4)
        (If (Move 1.0) 1.0 (If (Move 0.0) 1.0 (Move 0.2)))
        (If (Move 0.8) 1.0 (If (Move 0.0) 1.0 (Move 0.2))))
    (If (ReadSensorIsObject 0.8)
        (If (ReadSensorShouldPass 0.8)
            (Move 0.8)
            (If (Move 0.0) 1.0 (If (Move 0.2) 1.0 (Move 0.6))))
        (If (ReadSensorIsObject 1.0)
            (If (ReadSensorShouldPass 1.0)
                (If (Move 0.0) 1.0 (If (Move 0.2) 1.0 (Move 0.6)))
                (Move 1.0))
            0.0)))
