# OpenRDW's cross tracking space (a cross: a 6.67 m centre square with four arms 13.33 m long, 400 m²) with obstacle type 1 (1 obstacle).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateCrossTrackingSpace(obstacleType = 1);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-cross-1
description: "OpenRDW's cross tracking space (a cross: a 6.67 m centre square with four arms 13.33 m long, 400 m²) with obstacle type 1 (1 obstacle)"
environment:
  boundary: [[3.333333, 3.333333], [3.333333, 16.666667], [-3.333333, 16.666667], [-3.333333, 3.333333], [-16.666667, 3.333333], [-16.666667, -3.333333], [-3.333333, -3.333333], [-3.333333, -16.666667], [3.333333, -16.666667], [3.333333, -3.333333], [16.666667, -3.333333], [16.666667, 3.333333]]
  obstacles:
    - [[-0.25, 12.666667], [-0.25, -12.666667], [0.25, -12.666667], [0.25, 12.666667]]
