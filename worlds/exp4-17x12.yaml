# Variant of Experiment 4 (Williams, Bera & Manocha 2021) that follows the paper's supplementary
# table "Experiment 4 (virtual)" (tab:env_config) literally: a 17×12 m virtual room
# ((-11, -6), (6, -6), (6, 6), (-11, 6)) instead of the 10×10 m room of the paper's text and the
# authors' ORCA code (docs/differences.md#exp4-room). The physical room is the table's
# "Experiment 4 (physical)" (= Experiment 2's). The moving obstacles are as in worlds/exp4.yaml
# (docs/model.md#orca). Prefer worlds/exp4.yaml to reproduce the paper's results.
schema: 1
name: exp4-17x12
description: "Paper Exp 4 with the supplementary table's 17×12 m virtual room and four ORCA walkers."

physical:
  boundary: [[-5, -5], [5, -5], [5, 5], [-5, 5]]
  obstacles:
    - [[-4.5, -4.5], [-2.5, -4.5], [-2.5, -2.5], [-4.5, -2.5]]   # Obstacle 1
    - [[-2, -1], [2, -1], [2, 1], [-2, 1]]                       # Obstacle 2
    - [[-2, 4], [2, 4], [2, 5], [-2, 5]]                         # Obstacle 3 (shares the wall y = 5)

virtual:
  boundary: [[-11, -6], [6, -6], [6, 6], [-11, 6]]
  moving_obstacles:
    - {radius_m: 0.5, sides: 8, count: 4, motion: orca}

path:
  model: orca
  obstacle_geometry: none   # as in worlds/exp4.yaml (the authors' ORCA agents have no vertices)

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
