# OpenRDW's rectangle tracking space (a 20 × 20 m square, 400 m²) with obstacle type 1 (1 obstacle).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateRectangleTrackingSpace(obstacleType = 1);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-rectangle-1
description: "OpenRDW's rectangle tracking space (a 20 × 20 m square, 400 m²) with obstacle type 1 (1 obstacle)"
environment:
  boundary: [[10, 10], [-10, 10], [-10, -10], [10, -10]]
  obstacles:
    - [[3, 3], [-3, 3], [-3, -3], [3, -3]]
