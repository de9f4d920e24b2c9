; Filtering-membrane reference controller: a module with an acceptable object
; resting on it (ReadSensorShouldPass looking up, +Z) steps out from under it
; (-X, +X, +Y, -Y in turn), so the object falls a cell; the module below then
; sees it and does the same, until it leaves through the bottom. Rejected
; objects are left alone. (The built-in Drop steps out from under any object,
; in the order -X, +X, -Y, +Y, and otherwise runs NormalizeDensity.)
; Conditions (truth: > 0) all read booleans: ReadSensorShouldPass (an object
; above whose value is over 0.5) and each Move's success.
(If (ReadSensorShouldPass 0.0)
    (If (Move 1.0) 1.0 (If (Move 0.8) 1.0 (If (Move 0.4) 1.0 (Move 0.6))))
    0.0)
