; Sorting-membrane reference controller, built on the filter's solution as the
; paper builds it (section 5.4: Drop). Assumes the task's membrane: layers at
; z = 2, 3, 4, the object arriving on top at z = 5.
; - A top-layer module with an object resting on it drops it into the membrane,
;   stepping out from under it away from the object's goal end (-X for a high
;   value, +X for a low one; otherwise as Drop does), so it ends up behind it.
;   A module deeper in the membrane holds an object resting on it, so the object
;   travels inside the membrane instead of falling straight through.
; - A module with the object beside it pushes it toward its end (a move into an
;   object's cell pushes it when the cell beyond is free); a module in its way
;   steps aside, down first: stepping down into a hole of the layer below, it
;   leaves its cell to the object and holds it up from below once it arrives.
; Conditions (truth: > 0) all read booleans: ReadSensorIsObject, ReadSensorShouldPass,
; LT (GetZ below 3.5: not the top layer) and each Move's success.
(If (ReadSensorIsObject 0.0)
    (If (LT (GetZ) 3.5)
        0.0
        (If (ReadSensorShouldPass 0.0)
            (If (Move 1.0) 1.0 (Drop))
            (If (Move 0.8) 1.0 (Drop))))
    (If (ReadSensorIsObject 0.8)
        (If (ReadSensorShouldPass 0.8)
            (Move 0.8)
            (If (Move 0.2) 1.0 (If (Move 0.4) 1.0 (Move 0.6))))
        (If (ReadSensorIsObject 1.0)
            (If (ReadSensorShouldPass 1.0)
                (If (Move 0.2) 1.0 (If (Move 0.4) 1.0 (Move 0.6)))
                (Move 1.0))
            0.0)))
