# Experiment 1 of Williams, Bera & Manocha (2021), "Redirected Walking in Static and Dynamic
# Scenes Using Visibility Polygons": static scene, 12×12 m office-like physical room, 17×12 m
# virtual room with two more boxes.
# Source: the paper's supplementary table "Experiment 1 (physical)" / "Experiment 1 (virtual)"
# (tab:env_config1, paper §"Environment Layouts"), coordinates copied exactly; the authors'
# environment files (boundaries and obstacles office_small.txt, physical, and
# office_small_truncated.txt, virtual, under envs/ in github.com/pasumi/pasumi) match the table.
# User and path: paper defaults (walker.defaults, docs/model.md#user, docs/model.md#waypoints).
schema: 1
name: exp1
description: "Paper Exp 1: 12×12 m physical office with four 3×3 m boxes; 17×12 m virtual office with six."

physical:
  boundary: [[-6, -6], [6, -6], [6, 6], [-6, 6]]
  obstacles:
    - [[-4, -4], [-1, -4], [-1, -1], [-4, -1]]   # Obstacle 1
    - [[1, -4], [4, -4], [4, -1], [1, -1]]       # Obstacle 2
    - [[1, 1], [4, 1], [4, 4], [1, 4]]           # Obstacle 3
    - [[-4, 1], [-1, 1], [-1, 4], [-4, 4]]       # Obstacle 4

virtual:
  boundary: [[-11, -6], [6, -6], [6, 6], [-11, 6]]
  obstacles:
    - [[-4, -4], [-1, -4], [-1, -1], [-4, -1]]   # Obstacle 1
    - [[1, -4], [4, -4], [4, -1], [1, -1]]       # Obstacle 2
    - [[1, 1], [4, 1], [4, 4], [1, 4]]           # Obstacle 3
    - [[-4, 1], [-1, 1], [-1, 4], [-4, 4]]       # Obstacle 4
    - [[-9, 1], [-6, 1], [-6, 4], [-9, 4]]       # Obstacle 5
    - [[-9, -4], [-6, -4], [-6, -1], [-9, -1]]   # Obstacle 6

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
