# OpenRDW's L tracking space (an L of three 11.55 m squares, 400 m²) with obstacle type 2 (2 obstacles).
# Physical: the environment file openrdw-L-2.yaml; virtual: openrdw-open.yaml (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-L-2
description: "OpenRDW's L tracking space (an L of three 11.55 m squares, 400 m²) with obstacle type 2 (2 obstacles) / OpenRDW's open virtual space"
physical: {include: ../environments/openrdw-L-2.yaml}
virtual: {include: ../environments/openrdw-open.yaml}
path: {model: random_turn}   # or turn_90, straight, sawtooth, circle, figure_eight, replay
