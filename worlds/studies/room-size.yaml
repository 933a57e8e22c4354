# Resets against room size (docs/model.md#room-size-study): OpenRDW's square tracking space at
# 5 to 30 m, the standard controllers with the 2:1 turn and R2FD, OpenRDW's 400 m of random turns
# (1200 trials; about 7 minutes with 2 workers).
#   walker experiment worlds/studies/room-size.yaml --paths 20 --workers 2 --out runs/room-size
schema: 1
name: room-size
worlds: [room-size-square.yaml]
controllers: [s2c, s2o, apf, arc, vispoly]
paths: 20
seed: 0
sweep:
  room_size_m: [5, 10, 15, 20, 25, 30]
  reset: [two_one, r2fd]
