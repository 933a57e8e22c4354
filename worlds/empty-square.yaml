# A plain pair of empty rooms for tests and demos (not from the paper): a 10×10 m physical room
# (the size of the paper's Experiment 2/4 physical room, paper §"Environment Pairs") and a
# 20×20 m virtual room (the size of Experiment 2's virtual room), no obstacles.
schema: 1
name: empty-square
description: "Empty 10×10 m physical room, empty 20×20 m virtual room."

physical:
  boundary: [[-5, -5], [5, -5], [5, 5], [-5, 5]]

virtual:
  boundary: [[-10, -10], [10, -10], [10, 10], [-10, 10]]
