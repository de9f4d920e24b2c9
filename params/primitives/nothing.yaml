# A set from which only doing nothing can be made: the baseline condition of
# experiments whose claim is "the GP beats doing nothing".
name: nothing
description: constants only (every program does nothing)
primitives: [ProgN]
constants: [0.0]
progn_arity: [2, 2]
