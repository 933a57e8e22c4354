# Experiment 4 of Williams, Bera & Manocha (2021): dynamic scene. Physical = Experiment 2's
# 10×10 m room with three boxes; virtual = an empty 10×10 m room with four moving circles
# (radius 0.5 m, drawn as 8-gons) that walk with the user on ORCA paths generated per trial.
# Sources: physical — the paper's supplementary table "Experiment 4 (physical)" (tab:env_config,
# identical to Experiment 2's physical room); virtual — the paper's text ("an empty 10m × 10m
# environment with four dynamic, circular obstacles", §"Environment Pairs") and the authors' ORCA
# code (pasumi@c942b8e src/motion_model.cpp: the 10×10 room ±5, four virtual circles r = 0.5 m,
# 8-gons, ORCA with neighbourDist 15, maxNeighbours 10, horizons 2 s, 43 goal rounds; the ORCA
# parameters are walker.defaults.ORCA_PARAMS, docs/model.md#orca).
#
# NOTE: the supplementary table's "Experiment 4 (virtual)" boundary is 17×12 m
# ((-11, -6), (6, -6), (6, 6), (-11, 6)), which disagrees with the paper's text and with the
# authors' ORCA code (10×10 m). This file follows the text and the code; the table's variant is
# worlds/exp4-17x12.yaml (docs/differences.md#exp4-room).
#
# NOTE: obstacle geometry. In the authors' on-line ORCA code path the four circles have no polygon
# (their vertices are built only when pre-recorded CSV paths are loaded; docs/differences.md#exp4-geometry):
# ORCA moves them, but ARC, Vis-Poly and R2FD never see them. This file follows the code that
# produced the paper's numbers (path.obstacle_geometry: none; the circles still move and still
# count as virtual contacts). The paper's text has them seen by every controller: set
# obstacle_geometry: polygon. Seed 0, 100 paths, same paths both ways:
# none -> medians Vis-Poly 31, ARC 35.5, psi -5.6 (paper 31, 37, -5.68); polygon -> 48, 46, +4.0.
schema: 1
name: exp4
description: "Paper Exp 4: Exp 2's physical room; empty 10×10 m virtual room with four ORCA walkers (r = 0.5 m)."

physical:
  boundary: [[-5, -5], [5, -5], [5, 5], [-5, 5]]
  obstacles:
    - [[-4.5, -4.5], [-2.5, -4.5], [-2.5, -2.5], [-4.5, -2.5]]   # Obstacle 1
    - [[-2, -1], [2, -1], [2, 1], [-2, 1]]                       # Obstacle 2
    - [[-2, 4], [2, 4], [2, 5], [-2, 5]]                         # Obstacle 3 (shares the wall y = 5)

virtual:
  boundary: [[-5, -5], [5, -5], [5, 5], [-5, 5]]
  moving_obstacles:
    - {radius_m: 0.5, sides: 8, count: 4, motion: orca}   # four virtual 8-gons, r = 0.5 m

path:
  model: orca           # user + the four circles simulated by ORCA, per trial (docs/model.md#orca)
  obstacle_geometry: none   # the authors' on-line ORCA agents have no vertices (NOTE above)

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
