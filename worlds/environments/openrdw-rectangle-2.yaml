# OpenRDW's rectangle tracking space (a 20 × 20 m square, 400 m²) with obstacle type 2 (4 obstacles).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateRectangleTrackingSpace(obstacleType = 2);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-rectangle-2
description: "OpenRDW's rectangle tracking space (a 20 × 20 m square, 400 m²) with obstacle type 2 (4 obstacles)"
environment:
  boundary: [[10, 10], [-10, 10], [-10, -10], [10, -10]]
  obstacles:
    - [[5, 5], [3, 5], [3, 3], [5, 3]]
    - [[-3, 5], [-5, 5], [-5, 3], [-3, 3]]
    - [[-3, -3], [-5, -3], [-5, -5], [-3, -5]]
    - [[5, -3], [3, -3], [3, -5], [5, -5]]
