# An open virtual space: an empty 1000 × 1000 m square (OpenRDW's virtual space has no walls).
# Every OpenRDW path (400 m by default) fits from most start poses; walker redraws the
# virtual start pose until the whole path fits (docs/model.md#openrdw-paths).
schema: 1
name: openrdw-open
description: "An open virtual space: an empty 1000 × 1000 m square (OpenRDW's virtual space has no walls)"
environment:
  boundary: [[-500, -500], [500, -500], [500, 500], [-500, 500]]
