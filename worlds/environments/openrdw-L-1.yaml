# OpenRDW's L tracking space (an L of three 11.55 m squares, 400 m²) with obstacle type 1 (1 obstacle).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateL_ShapeTrackingSpace(obstacleType = 1);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-L-1
description: "OpenRDW's L tracking space (an L of three 11.55 m squares, 400 m²) with obstacle type 1 (1 obstacle)"
environment:
  boundary: [[5.773503, 5.773503], [5.773503, 17.320508], [-5.773503, 17.320508], [-5.773503, -5.773503], [17.320508, -5.773503], [17.320508, 5.773503]]
  obstacles:
    - [[2, 2], [-2, 2], [-2, -2], [2, -2]]
