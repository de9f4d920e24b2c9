; Tower reference controller: a module left of the tower's column (x = 5)
; slides +X ((Move 0.8), direction 4), a module in the column climbs (+Z,
; direction 0) until the world's top stops it; the next one takes its place
; below, so the tower fills from the top down.
(If (LT (GetX) 4.5)
    (Move 0.8)
    (Move 0.0))
