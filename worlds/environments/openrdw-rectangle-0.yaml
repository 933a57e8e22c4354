# OpenRDW's rectangle tracking space (a 20 × 20 m square, 400 m²) with obstacle type 0 (0 obstacles).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateRectangleTrackingSpace(obstacleType = 0);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-rectangle-0
description: "OpenRDW's rectangle tracking space (a 20 × 20 m square, 400 m²) with obstacle type 0 (0 obstacles)"
environment:
  boundary: [[10, 10], [-10, 10], [-10, -10], [10, -10]]
