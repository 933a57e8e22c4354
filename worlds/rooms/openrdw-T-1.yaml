# OpenRDW's T tracking space (a T: a 25 × 10 m bar and a 10 × 15 m stem, 400 m²) with obstacle type 1 (1 obstacle).
# Physical: the environment file openrdw-T-1.yaml; virtual: openrdw-open.yaml (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-T-1
description: "OpenRDW's T tracking space (a T: a 25 × 10 m bar and a 10 × 15 m stem, 400 m²) with obstacle type 1 (1 obstacle) / OpenRDW's open virtual space"
physical: {include: ../environments/openrdw-T-1.yaml}
virtual: {include: ../environments/openrdw-open.yaml}
path: {model: random_turn}   # or turn_90, straight, sawtooth, circle, figure_eight, replay
