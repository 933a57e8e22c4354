# OpenRDW's square tracking space, 5 × 5 m, no obstacles.
# Physical: the environment file openrdw-square-5.yaml; virtual: openrdw-open.yaml (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-square-5
description: "OpenRDW's square tracking space, 5 × 5 m, no obstacles / OpenRDW's open virtual space"
physical: {include: ../environments/openrdw-square-5.yaml}
virtual: {include: ../environments/openrdw-open.yaml}
path: {model: random_turn}   # or turn_90, straight, sawtooth, circle, figure_eight, replay
