# A lab with a cart (not from the paper): a 9×8 m tracked space across which a 1.8 m square cart
# is pushed back and forth at 1.2 m/s, while the user explores a 15×15 m virtual room with a few
# boxes. The cart is wider than the user's body: a user it runs over has their centre inside it,
# farther than their radius from every edge, and is still in contact (docs/model.md#contact-truth).
# tests/test_contacts.py and tests/test_fused.py walk it.
schema: 1
name: cart
description: "Demo: a 1.8 m square cart pushed across a 9×8 m physical room at 1.2 m/s; 15×15 m virtual room with boxes."

physical:
  boundary: [[-4.5, -4], [4.5, -4], [4.5, 4], [-4.5, 4]]
  moving_obstacles:
    - name: cart
      radius_m: 1.2728      # a square of 1.8 m sides (circumradius 0.9·√2), inradius 0.9 m
      sides: 4
      motion: waypoints
      waypoints: [[-3.2, 0], [3.2, 0]]
      speed_mps: 1.2
      loop: true

virtual:
  boundary: [[-7.5, -7.5], [7.5, -7.5], [7.5, 7.5], [-7.5, 7.5]]
  obstacles:
    - {name: crate, vertices: [[-4, -4], [-2, -4], [-2, -2], [-4, -2]]}
    - {name: table, vertices: [[1, -1], [4, -1], [4, 0.5], [1, 0.5]]}
    - {name: shelf, vertices: [[-5, 3], [-1, 3], [-1, 4], [-5, 4]]}

path:
  model: waypoints
