# OpenRDW's triangle tracking space (an equilateral triangle of side 30.39 m, 400 m²) with obstacle type 0 (0 obstacles).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateTriangleTrackingSpace(obstacleType = 0);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-triangle-0
description: "OpenRDW's triangle tracking space (an equilateral triangle of side 30.39 m, 400 m²) with obstacle type 0 (0 obstacles)"
environment:
  boundary: [[0, 17.547654], [-15.196714, -8.773827], [15.196714, -8.773827]]
