# OpenRDW's triangle tracking space (an equilateral triangle of side 30.39 m, 400 m²) with obstacle type 1 (1 obstacle).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateTriangleTrackingSpace(obstacleType = 1);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-triangle-1
description: "OpenRDW's triangle tracking space (an equilateral triangle of side 30.39 m, 400 m²) with obstacle type 1 (1 obstacle)"
environment:
  boundary: [[0, 17.547654], [-15.196714, -8.773827], [15.196714, -8.773827]]
  obstacles:
    - [[3, 1.732051], [-3, 1.732051], [0, -3.464102]]
