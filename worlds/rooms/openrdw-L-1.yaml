# OpenRDW's L tracking space (an L of three 11.55 m squares, 400 m²) with obstacle type 1 (1 obstacle).
# Physical: the environment file openrdw-L-1.yaml; virtual: openrdw-open.yaml (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-L-1
description: "OpenRDW's L tracking space (an L of three 11.55 m squares, 400 m²) with obstacle type 1 (1 obstacle) / OpenRDW's open virtual space"
physical: {include: ../environments/openrdw-L-1.yaml}
virtual: {include: ../environments/openrdw-open.yaml}
path: {model: random_turn}   # or turn_90, straight, sawtooth, circle, figure_eight, replay
