# OpenRDW's T tracking space (a T: a 25 × 10 m bar and a 10 × 15 m stem, 400 m²) with obstacle type 0 (0 obstacles).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateT_ShapeTrackingSpace(obstacleType = 0);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-T-0
description: "OpenRDW's T tracking space (a T: a 25 × 10 m bar and a 10 × 15 m stem, 400 m²) with obstacle type 0 (0 obstacles)"
environment:
  boundary: [[12.5, 5], [-12.5, 5], [-12.5, -5], [-5, -5], [-5, -20], [5, -20], [5, -5], [12.5, -5]]
