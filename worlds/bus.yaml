# A virtual street with buses (not from the paper): in a 12×12 m virtual square two 8-gons of
# radius 2 m (bus-sized bodies, wider than the user) cross at 15 and 20 m/s; the physical room is
# an empty 10×10 m space. A bus that passes over the user holds their centre: the body is in
# virtual contact though farther than its radius from every edge, and fast bodies can do so
# between two frames (docs/model.md#contact-truth). tests/test_contacts.py and tests/test_fused.py
# walk it.
schema: 1
name: bus
description: "Demo: two 2 m 8-gons crossing a 12×12 m virtual square at 15 and 20 m/s; empty 10×10 m physical room."

physical:
  boundary: [[-5, -5], [5, -5], [5, 5], [-5, 5]]

virtual:
  boundary: [[-6, -6], [6, -6], [6, 6], [-6, 6]]
  moving_obstacles:
    - name: bus east
      radius_m: 2.0
      motion: waypoints
      waypoints: [[-4, -1.5], [4, -1.5]]
      speed_mps: 15
      loop: true
    - name: bus north
      radius_m: 2.0
      motion: waypoints
      waypoints: [[1.5, -4], [1.5, 4]]
      speed_mps: 20
      loop: true

path:
  model: waypoints
