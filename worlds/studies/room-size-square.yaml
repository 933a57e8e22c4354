# The world of room-size.yaml: OpenRDW's square tracking space (scaled by the study's
# room_size_m sweep) with OpenRDW's open virtual space and its random-turn path
# (docs/model.md#openrdw-rooms, docs/model.md#openrdw-paths).
schema: 1
name: openrdw-square
description: "OpenRDW's square tracking space, no obstacles, scaled by the study; open virtual space; random turns"
physical: {include: ../environments/openrdw-square-5.yaml}
virtual: {include: ../environments/openrdw-open.yaml}
path: {model: random_turn, length_m: 400}   # OpenRDW's RandomTurn: 400 m
