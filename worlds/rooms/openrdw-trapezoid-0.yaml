# OpenRDW's trapezoid tracking space (a trapezoid 23.09 m wide with parallel sides of 23.09 and 11.55 m, 400 m²) with obstacle type 0 (0 obstacles).
# Physical: the environment file openrdw-trapezoid-0.yaml; virtual: openrdw-open.yaml (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-trapezoid-0
description: "OpenRDW's trapezoid tracking space (a trapezoid 23.09 m wide with parallel sides of 23.09 and 11.55 m, 400 m²) with obstacle type 0 (0 obstacles) / OpenRDW's open virtual space"
physical: {include: ../environments/openrdw-trapezoid-0.yaml}
virtual: {include: ../environments/openrdw-open.yaml}
path: {model: random_turn}   # or turn_90, straight, sawtooth, circle, figure_eight, replay
