# OpenRDW's cross tracking space (a cross: a 6.67 m centre square with four arms 13.33 m long, 400 m²) with obstacle type 0 (0 obstacles).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateCrossTrackingSpace(obstacleType = 0);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-cross-0
description: "OpenRDW's cross tracking space (a cross: a 6.67 m centre square with four arms 13.33 m long, 400 m²) with obstacle type 0 (0 obstacles)"
environment:
  boundary: [[3.333333, 3.333333], [3.333333, 16.666667], [-3.333333, 16.666667], [-3.333333, 3.333333], [-16.666667, 3.333333], [-16.666667, -3.333333], [-3.333333, -3.333333], [-3.333333, -16.666667], [3.333333, -16.666667], [3.333333, -3.333333], [16.666667, -3.333333], [16.666667, 3.333333]]
