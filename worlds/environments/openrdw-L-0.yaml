# OpenRDW's L tracking space (an L of three 11.55 m squares, 400 m²) with obstacle type 0 (0 obstacles).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateL_ShapeTrackingSpace(obstacleType = 0);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-L-0
description: "OpenRDW's L tracking space (an L of three 11.55 m squares, 400 m²) with obstacle type 0 (0 obstacles)"
environment:
  boundary: [[5.773503, 5.773503], [5.773503, 17.320508], [-5.773503, 17.320508], [-5.773503, -5.773503], [17.320508, -5.773503], [17.320508, 5.773503]]
