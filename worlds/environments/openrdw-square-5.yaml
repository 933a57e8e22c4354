# OpenRDW's square tracking space, 5 × 5 m, no obstacles.
# Source: OpenRDW Others/TrackingSpaceGenerator.cs (github.com/yaoling1997/OpenRDW), GenerateRectangleTrackingSpace(0, ..., squareWidth, squareWidth) for TrackingSpaceChoice.Square;
# squareWidth = 5 m as in OpenRDW/Assets/OpenRDW/Scenes/OpenRDW Scene.unity;
# written by scripts/openrdw_rooms.py (docs/model.md#openrdw-rooms).
schema: 1
name: openrdw-square-5
description: "OpenRDW's square tracking space, 5 × 5 m, no obstacles"
environment:
  boundary: [[2.5, 2.5], [-2.5, 2.5], [-2.5, -2.5], [2.5, -2.5]]
