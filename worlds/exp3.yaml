# Experiment 3 of Williams, Bera & Manocha (2021): static scene pairing Experiment 1's physical
# room with Experiment 2's virtual room.
# Source: the paper's supplementary table "Experiment 3 (physical)" / "Experiment 3 (virtual)"
# (tab:env_config3, paper §"Environment Layouts"), coordinates copied exactly; the paper's
# §"Environment Pairs": "Experiment 3 uses the PE from Experiment 1 and the VE from Experiment 2".
schema: 1
name: exp3
description: "Paper Exp 3: Exp 1's 12×12 m physical office with Exp 2's 20×20 m virtual room."

physical:
  boundary: [[-6, -6], [6, -6], [6, 6], [-6, 6]]
  obstacles:
    - [[-4, -4], [-1, -4], [-1, -1], [-4, -1]]   # Obstacle 1
    - [[1, -4], [4, -4], [4, -1], [1, -1]]       # Obstacle 2
    - [[1, 1], [4, 1], [4, 4], [1, 4]]           # Obstacle 3
    - [[-4, 1], [-1, 1], [-1, 4], [-4, 4]]       # Obstacle 4

virtual:
  boundary: [[10, -10], [10, 10], [-10, 10], [-10, -10]]
  obstacles:
    - [[-4.5, -4.5], [-2.5, -4.5], [-3.5, -2.5]]                              # Obstacle 1: triangle
    - [[0, 2], [2, 1], [1, -2], [-1, -2], [-2, 1]]                            # Obstacle 2: pentagon (clockwise)
    - [[-2, 4], [2, 4], [2, 5], [-2, 5]]                                      # Obstacle 3
    - [[-8.5, 8.5], [-8.5, 2.5], [-6.5, 2.5], [-7, 7], [-2.5, 6.5], [-2.5, 8.5]]  # Obstacle 4: non-convex hexagon
    - [[-8, -1], [-8, -2], [-7, -2], [-7, -1]]                                # Obstacle 5
    - [[-7, -3], [-7, -4], [-6, -4], [-6, -3]]                                # Obstacle 6
    - [[-9, -5], [-9, -7], [-8, -7], [-8, -5]]                                # Obstacle 7
    - [[-6, -9], [-3, -7], [-3, -6], [-7, -8]]                                # Obstacle 8
    - [[3, -4], [3, -8], [7, -8], [7, -4]]                                    # Obstacle 9 (clockwise)
    - [[5, 9], [4, 8], [8, 4], [8, 8]]                                        # Obstacle 10

path:
  model: waypoints      # Azmandian-style random waypoints (docs/model.md#waypoints): 100 legs of 2–6 m

# The authors' rules, as in their C++ simulator (what produced the paper's numbers; walker's
# defaults differ, see docs/model.md#authors): only the user's centre is kept out of walls and
# obstacles, "facing an edge" uses the edge's infinite line, reset directions are not checked,
# physical moving obstacles pause at every reset start, and S2C and MR2C steer toward the
# hard-coded origin with MR2C's tilt normal taken from the line through it.
simulation:
  contact: centre
  facing_normal: line
  reset_escape: false
  moving_pause: authors
controllers:
  s2c: {center: origin}
resets:
  mr2c: {center: origin, normal: origin_line}
