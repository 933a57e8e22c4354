# OpenRDW's cross tracking space (a cross: a 6.67 m centre square with four arms 13.33 m long, 400 m²) with obstacle type 1 (1 obstacle).
# Physical: the environment file openrdw-cross-1.yaml; virtual: openrdw-open.yaml (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-cross-1
description: "OpenRDW's cross tracking space (a cross: a 6.67 m centre square with four arms 13.33 m long, 400 m²) with obstacle type 1 (1 obstacle) / OpenRDW's open virtual space"
physical: {include: ../environments/openrdw-cross-1.yaml}
virtual: {include: ../environments/openrdw-open.yaml}
path: {model: random_turn}   # or turn_90, straight, sawtooth, circle, figure_eight, replay
