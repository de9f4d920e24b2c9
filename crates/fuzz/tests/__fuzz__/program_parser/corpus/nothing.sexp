; Does nothing: the baseline every controller must beat.
0.0
