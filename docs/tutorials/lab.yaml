# Our lab, measured from its south-west corner (metres; x east, y north).
schema: 1
name: lab
description: "Our L-shaped lab: a pillar near the middle, a desk against the south wall."

physical:                  # the room the user really walks in
  boundary: [[0, 0], [8, 0], [8, 4], [5, 4], [5, 7], [0, 7]]
  obstacles:
    - name: pillar
      vertices: [[2.4, 2.4], [2.9, 2.4], [2.9, 2.9], [2.4, 2.9]]
    - name: desk           # flush against the south wall: touching is allowed
      vertices: [[5.8, 0], [7.4, 0], [7.4, 0.8], [5.8, 0.8]]

virtual:                   # what the user sees: a 20 x 20 m hall with three shelves
  boundary: [[-10, -10], [10, -10], [10, 10], [-10, 10]]
  obstacles:
    - [[-6, -6], [-3, -6], [-3, -4], [-6, -4]]
    - [[2, 3], [5, 3], [5, 4], [2, 4]]
    - [[-2, 5], [-1, 5], [-1, 8], [-2, 8]]

path:                      # random waypoints in the virtual hall, 2-6 m apart
  model: waypoints
  waypoints: 30            # per path (the paper's 100 make ~350 m; 30 make ~110 m)
