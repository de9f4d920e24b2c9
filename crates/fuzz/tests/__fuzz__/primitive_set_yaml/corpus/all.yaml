# Every registered primitive.
name: all
description: every registered primitive
primitives: [all]
