# OpenRDW's rectangle tracking space (a 20 × 20 m square, 400 m²) with obstacle type 1 (1 obstacle).
# Physical: the environment file openrdw-rectangle-1.yaml; virtual: openrdw-open.yaml (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-rectangle-1
description: "OpenRDW's rectangle tracking space (a 20 × 20 m square, 400 m²) with obstacle type 1 (1 obstacle) / OpenRDW's open virtual space"
physical: {include: ../environments/openrdw-rectangle-1.yaml}
virtual: {include: ../environments/openrdw-open.yaml}
path: {model: random_turn}   # or turn_90, straight, sawtooth, circle, figure_eight, replay
