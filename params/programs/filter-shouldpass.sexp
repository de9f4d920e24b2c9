; Filtering-membrane reference controller: a module with an acceptable object
; resting on it (ReadSensorShouldPass looking up, +Z) moves out from under it
; (Drop), so the object falls a cell; the module below then sees it and does the
; same, until it leaves through the bottom. Rejected objects are left alone.
(If (ReadSensorShouldPass 0.4) (Drop) 0.0)
