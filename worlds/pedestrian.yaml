# Demo of a PHYSICAL moving obstacle (not from the paper): another person walks back and forth
# across the middle of an empty 8×8 m tracked space while the user explores a 15×15 m virtual
# room with a few boxes. Physical moving obstacles pause during resets like the authors' ones
# (docs/model.md#moving-pause); the person is sampled into one position per frame
# at load time (docs/world-format.md#moving-obstacles).
schema: 1
name: pedestrian
description: "Demo: a person (r = 0.3 m) pacing across an 8×8 m physical room; 15×15 m virtual room with boxes."

physical:
  boundary: [[-4, -4], [4, -4], [4, 4], [-4, 4]]
  moving_obstacles:
    - name: pedestrian
      radius_m: 0.3
      motion: waypoints
      waypoints: [[-3, 0], [3, 0]]   # west to east through the middle of the room
      speed_mps: 0.6
      loop: true                      # back and forth for ever

virtual:
  boundary: [[-7.5, -7.5], [7.5, -7.5], [7.5, 7.5], [-7.5, 7.5]]
  obstacles:
    - {name: crate, vertices: [[-4, -4], [-2, -4], [-2, -2], [-4, -2]]}
    - {name: table, vertices: [[1, -1], [4, -1], [4, 0.5], [1, 0.5]]}
    - {name: shelf, vertices: [[-5, 3], [-1, 3], [-1, 4], [-5, 4]]}
    - {name: pillar, vertices: [[3, 4], [4, 4], [4, 5], [3, 5]]}

path:
  model: waypoints
