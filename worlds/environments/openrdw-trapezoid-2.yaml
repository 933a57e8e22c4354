# OpenRDW's trapezoid tracking space (a trapezoid 23.09 m wide with parallel sides of 23.09 and 11.55 m, 400 m²) with obstacle type 2 (3 obstacles).
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateTrapezoidTrackingSpace(obstacleType = 2);
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-trapezoid-2
description: "OpenRDW's trapezoid tracking space (a trapezoid 23.09 m wide with parallel sides of 23.09 and 11.55 m, 400 m²) with obstacle type 2 (3 obstacles)"
environment:
  boundary: [[-11.547005, 8.660254], [-11.547005, -14.433757], [11.547005, -2.886751], [11.547005, 8.660254]]
  obstacles:
    - [[1, -1], [-1, -1], [-1, -3], [1, -3]]
    - [[-3.773503, 6.330127], [-7.773503, 6.330127], [-7.773503, 2.330127], [-3.773503, 2.330127]]
    - [[7.773503, 6.330127], [3.773503, 6.330127], [3.773503, 2.330127], [7.773503, 2.330127]]
