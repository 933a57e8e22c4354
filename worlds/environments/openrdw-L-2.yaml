# OpenRDW's L tracking space (an L of three 11.55 m squares, 400 m²) with obstacle type 2 (2 obstacles).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateL_ShapeTrackingSpace(obstacleType = 2);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-L-2
description: "OpenRDW's L tracking space (an L of three 11.55 m squares, 400 m²) with obstacle type 2 (2 obstacles)"
environment:
  boundary: [[5.773503, 5.773503], [5.773503, 17.320508], [-5.773503, 17.320508], [-5.773503, -5.773503], [17.320508, -5.773503], [17.320508, 5.773503]]
  obstacles:
    - [[1, 6.773503], [1, 14.320508], [-1, 14.320508], [-1, 6.773503]]
    - [[6.773503, 1], [6.773503, -1], [14.320508, -1], [14.320508, 1]]
