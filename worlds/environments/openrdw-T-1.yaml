# OpenRDW's T tracking space (a T: a 25 × 10 m bar and a 10 × 15 m stem, 400 m²) with obstacle type 1 (1 obstacle).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateT_ShapeTrackingSpace(obstacleType = 1);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-T-1
description: "OpenRDW's T tracking space (a T: a 25 × 10 m bar and a 10 × 15 m stem, 400 m²) with obstacle type 1 (1 obstacle)"
environment:
  boundary: [[12.5, 5], [-12.5, 5], [-12.5, -5], [-5, -5], [-5, -20], [5, -20], [5, -5], [12.5, -5]]
  obstacles:
    - [[2, 2], [-2, 2], [-2, -2], [2, -2]]
