; Locomotion reference controller: every module slides +X (direction 4,
; (Move 0.8)) whenever it can. The front column leaves first and each column
; follows once the cell ahead is free, so the block marches as three columns
; a cell apart (three pieces, penalised) and its centroid passes the goal line.
(Move 0.8)
