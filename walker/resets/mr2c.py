"""Modified reset-to-centre (MR2C, Thomas et al. 2019), the reset of the paper's APF and S2C.

``mode="pasumi"`` (default) is the authors' ``modified_reset_to_center`` (pasumi@c942b8e
src/modified_reset_to_center.cpp; docs/model.md#mr2c), from the post-step physical position p, with
N the nearest physical object and C the centre (``center``: the room's centre by default,
docs/model.md#center; the authors hard-code the origin, ``center="origin"``):

1. N is a boundary edge: face C.
2. N is an obstacle: if neither rail p ± o → C ± o (o = r·unit(left normal of C − p), r the
   user radius) crosses one of N's edges, face C (a moving N is blocking iff its centre is closer
   than r to the segment p → C). Otherwise walk along N's nearest edge e (the first in the ring's
   counter-clockwise vertex order on distance ties), toward the end nearer C (ties → −e), tilted
   by atan(0.1) toward the normal n: direction ±e + 0.1·n.

``normal="edge_side"`` (default) takes n on p's side of the edge's own line: the tilt points away
from the obstacle. The authors take n on p's side of the line parallel to e **through the world
origin**, their hard-coded centre (``normal="origin_line"``; here the line goes through C, the same
line in every paper room with ``center="origin"``). It points into the obstacle when p lies between
the edge's line and that parallel line (docs/differences.md#mr2c-normal). While the body keeps 0.5 m
from every edge that happens almost only beside an obstacle's corner, where two edges are equally
near and the first one in vertex order is used (Exp 1 with APF: about 3 resets in 10); with a
centre-only check the tilt can then walk the user along the face into it, one reset per step. Each
policy instance counts, per run (since :meth:`bind`), the resets in which the origin-line normal
pointed into the obstacle: :attr:`MR2C.quirk_count` (whichever ``normal`` is in use).

Stall guard (``stall_guard=True``, default; it matters only with ``normal="origin_line"``). When the
tilt has walked the user up to the face, the first step after the reset is undone (the centre would
cross the edge), the next reset starts at exactly the same point, picks the same direction, and so
on for ever: the authors' loop never ends (docs/differences.md#mr2c-normal). Only then -- a reset
starting exactly where the slot's previous reset started, with the origin-line normal pointing into
the obstacle -- the edge-side normal is used for that reset (counted in :attr:`MR2C.guard_count`). A
trial in which the user makes any progress between resets is unchanged. (Under the default rules the
engine's reset escape, docs/model.md#escape, also keeps "face C" from pointing into a wall.)

Degenerate case: with p exactly on C, "face C" has no direction (and the corridor has length 0,
so nothing blocks it); the policy then turns the user around (−heading, a half turn), as the
gradient policies do.

``mode="openrdw2"`` is OpenRDW2's ``MR2C_Resetter.cs`` (docs/model.md#mr2c): face C unless the centre lies
behind the nearest obstacle point's tangent line (n·d ≤ 0, n = unit(p − nearest point)); then n
rotated 70° toward d's side.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from walker.geometry import (
    closest_point_on_segment,
    nearest_object,
    point_segment_distance,
    segments_intersect,
)
from walker.observation import Observation
from walker.params import Param
from walker.resets.base import ResetPolicy
from walker.world import CENTER_CHOICES, ObjectKind, World

__all__ = ["MR2C", "MR2C_TILT", "MR2C_LOOKAHEAD_M", "OPENRDW2_MR2C_ROTATION_RAD"]

MR2C_TILT = 0.1
"""Normal component added to the unit edge direction: a tilt of atan(0.1) = 5.71° (docs/model.md#mr2c)."""
MR2C_LOOKAHEAD_M = 1.0
"""The two candidate points p ± e are 1 m along the edge (docs/model.md#mr2c)."""
OPENRDW2_MR2C_ROTATION_RAD = math.radians(70.0)
"""OpenRDW2 turns the obstacle normal this far toward the centre's side (OpenRDW2 ``MR2C_Resetter.cs``)."""

_WALL = ObjectKind.WALL
_MOVING = ObjectKind.MOVING


@njit(cache=True)
def _rails_blocked(px, py, cx, cy, radius, ring_xy, start, stop):
    """True iff an edge of the ring crosses one of the rails p ± o → C ± o
    (``obstacle::is_blocking_path``, pasumi@c942b8e src/obstacle.cpp)."""
    vx = cx - px
    vy = cy - py
    n = math.hypot(vx, vy)
    if n == 0.0:
        return False
    ox = -vy / n * radius
    oy = vx / n * radius
    for i in range(start, stop):
        j = i + 1 if i + 1 < stop else start
        ax = ring_xy[i, 0]
        ay = ring_xy[i, 1]
        bx = ring_xy[j, 0]
        by = ring_xy[j, 1]
        if segments_intersect(px + ox, py + oy, cx + ox, cy + oy, ax, ay, bx, by):
            return True
        if segments_intersect(px - ox, py - oy, cx - ox, cy - oy, ax, ay, bx, by):
            return True
    return False


class _Obstacles(NamedTuple):
    """The physical environment as MR2C reads it: each slot's edges ``segs`` (B, M, 4) (the first
    ``n_segs`` used), rings ``ring_xy`` (B, R, 2) and moving centres ``centres`` (B, K, 2) at
    their current place. Of the objects, the first ``n_walls`` are the boundary's edges and
    those from ``first_moving`` on move."""

    segs: np.ndarray
    seg_obj: np.ndarray
    obj_kind: np.ndarray
    n_segs: int
    ring_xy: np.ndarray
    ring_off: np.ndarray
    centres: np.ndarray
    n_walls: int
    first_moving: int


class _Rule(NamedTuple):
    """MR2C's parameters as the kernel takes them (see the module docstring)."""

    cx: float
    cy: float
    radius: float
    """The user's radius: the rails' offset."""
    edge_side: bool
    stall_guard: bool
    openrdw2: bool


@njit(cache=True, inline="always")
def _unit(x, y):
    """``(x, y)`` made a unit vector; a zero vector stays zero."""
    n = math.hypot(x, y)
    if n > 0.0:
        x /= n
        y /= n
    return x, y


@njit(cache=True)
def _mr2c_kernel(slots, phys, env, rule, last_start, out, quirk, guarded):
    """Each slot of ``slots``'s direction into ``out``, whether the origin-line normal pointed
    into the obstacle (``quirk``) and whether the stall guard decided it (``guarded``);
    ``last_start`` (B, 2) is the guard's memory, updated in place."""
    segs, seg_obj, obj_kind, n_segs, ring_xy, ring_off, centres, n_walls, first_moving = env
    cx, cy, radius, edge_side, guard, openrdw2 = rule
    for i in range(slots.shape[0]):
        b = slots[i]
        px = phys[b, 0]
        py = phys[b, 1]
        # no progress since this slot's previous reset started (its first step was undone)
        stalled = guard and px == last_start[b, 0] and py == last_start[b, 1]
        last_start[b, 0] = px
        last_start[b, 1] = py
        quirk[i] = False
        guarded[i] = False
        obj, s, _ = nearest_object(px, py, segs[b], seg_obj, n_segs)
        if openrdw2:
            dx, dy = _unit(cx - px, cy - py)
            qx, qy = closest_point_on_segment(px, py, segs[b, s, 0], segs[b, s, 1],
                                              segs[b, s, 2], segs[b, s, 3])
            nx, ny = _unit(px - qx, py - qy)
            if nx * dx + ny * dy <= 0.0:
                # rotate n 70° toward the side of d (a tie, d = −n, turns clockwise)
                a = OPENRDW2_MR2C_ROTATION_RAD if nx * dy - ny * dx > 0.0 else \
                    -OPENRDW2_MR2C_ROTATION_RAD
                ca = math.cos(a)
                sa = math.sin(a)
                dx = ca * nx - sa * ny
                dy = sa * nx + ca * ny
            out[i, 0] = dx
            out[i, 1] = dy
            continue
        if px == cx and py == cy:
            # "face C" has no direction (and nothing blocks a corridor of length 0): half turn
            out[i, 0] = -math.cos(phys[b, 2])
            out[i, 1] = -math.sin(phys[b, 2])
            continue
        out[i, 0] = cx - px
        out[i, 1] = cy - py
        if obj_kind[obj] == _WALL:
            continue
        r = obj - n_walls + 1  # ring of this obstacle (ring 0 is the boundary)
        start = ring_off[r]
        stop = ring_off[r + 1]
        if obj_kind[obj] >= _MOVING:  # moving obstacles and other users
            k = obj - first_moving
            blocked = point_segment_distance(centres[b, k, 0], centres[b, k, 1], px, py,
                                             cx, cy) < radius
        else:
            blocked = _rails_blocked(px, py, cx, cy, radius, ring_xy[b], start, stop)
        if not blocked:
            continue
        # nearest edge in the ring's (counter-clockwise) vertex order, first on ties
        best = np.inf
        ex = 1.0
        ey = 0.0
        ax = 0.0
        ay = 0.0
        for v in range(start, stop):
            w = v + 1 if v + 1 < stop else start
            d = point_segment_distance(px, py, ring_xy[b, v, 0], ring_xy[b, v, 1],
                                       ring_xy[b, w, 0], ring_xy[b, w, 1])
            if d < best:
                best = d
                ax = ring_xy[b, v, 0]
                ay = ring_xy[b, v, 1]
                ex = ring_xy[b, w, 0] - ax
                ey = ring_xy[b, w, 1] - ay
        el = math.hypot(ex, ey)
        ex /= el
        ey /= el
        # origin-line normal: the left normal of e if it has a positive dot with p − C (the
        # authors: with p, their C being the origin), else the right one
        nx = -ey
        ny = ex
        if nx * (px - cx) + ny * (py - cy) <= 0.0:
            nx = -nx
            ny = -ny
        # the edge's own side of p (the fix); on the line itself keep the origin-line choice
        side = nx * (px - ax) + ny * (py - ay)
        if side < 0.0:
            quirk[i] = True
            if edge_side or stalled:
                guarded[i] = stalled and not edge_side
                nx = -nx
                ny = -ny
        la = MR2C_LOOKAHEAD_M
        da = math.hypot(px + la * ex - cx, py + la * ey - cy)
        db = math.hypot(px - la * ex - cx, py - la * ey - cy)
        sgn = 1.0 if da < db else -1.0
        out[i, 0] = sgn * ex + MR2C_TILT * nx
        out[i, 1] = sgn * ey + MR2C_TILT * ny


class MR2C(ResetPolicy):
    """Modified reset-to-centre (docs/model.md#mr2c; see the module docstring).

    Attributes
    ----------
    quirk_count : int
        Resets since :meth:`bind` in which the authors' origin-line normal pointed into the
        obstacle (with ``normal="edge_side"`` these are the resets the fix changed).
    guard_count : int
        Resets since :meth:`bind` that the stall guard changed (see the module docstring).
    """

    name = "mr2c"
    PARAMS = {
        "mode": Param(name="mode", default="pasumi", kind=str, choices=("pasumi", "openrdw2"),
                      cite="docs/model.md#mr2c; pasumi@c942b8e src/modified_reset_to_center.cpp",
                      doc="the authors' rule (corridor test, then along the nearest edge) or "
                          "OpenRDW2's (normal turned 70° when the centre is behind the tangent)"),
        "center": Param(name="center", default="room", kind=str, choices=CENTER_CHOICES,
                        cite="docs/model.md#center (room; origin: the authors hard-code "
                             "(0, 0); bbox)",
                        doc="the centre C: the room's centre (physical.center, or the centre of "
                            "the largest circle in the free space), (0, 0), or the boundary's "
                            "bounding-box centre"),
        "normal": Param(name="normal", default="edge_side", kind=str,
                        choices=("edge_side", "origin_line"),
                        cite="docs/differences.md#mr2c-normal (origin_line: the authors')",
                        doc="side of the tilt normal: p's side of the edge's own line, or of the "
                            "parallel line through the centre (the authors: the origin)"),
        "stall_guard": Param(name="stall_guard", default=True, kind=bool,
                             cite="docs/differences.md#mr2c-normal (the authors' loop never ends)",
                             doc="when a reset starts exactly where the slot's previous one did "
                                 "(its first step was undone) and the origin-line normal points "
                                 "into the obstacle, use the edge-side normal for this reset"),
    }

    def __init__(self, **params) -> None:
        super().__init__(**params)
        self.quirk_count = 0
        self.guard_count = 0
        self._last_start = np.full((0, 2), np.nan)
        self._guarded: np.ndarray | None = None

    def bind(self, world: World, n_slots: int) -> None:
        super().bind(world, n_slots)
        env = world.physical
        self.quirk_count = 0
        self.guard_count = 0
        self._last_start = np.full((n_slots, 2), np.nan)
        self._n_walls = int(env.ring_off[1] - env.ring_off[0])
        moving = np.flatnonzero(np.asarray(env.obj_kind) >= ObjectKind.MOVING)
        self._first_moving = int(moving[0]) if len(moving) else env.n_objects
        p = self.params
        cx, cy = env.named_center(str(p["center"]))
        self._rule = _Rule(float(cx), float(cy), float(world.user.radius_m),
                           p["normal"] == "edge_side", bool(p["stall_guard"]),
                           p["mode"] == "openrdw2")

    def start_trial(self, slot: int) -> None:
        """Forget ``slot``'s last reset start (the stall guard's memory)."""
        if slot < self._last_start.shape[0]:
            self._last_start[slot] = np.nan

    def directions(self, obs: Observation, slots: np.ndarray) -> np.ndarray:
        p = obs.physical
        out = np.empty((len(slots), 2))
        quirk = np.empty(len(slots), dtype=np.bool_)
        guarded = np.empty(len(slots), dtype=np.bool_)
        if self._last_start.shape[0] != obs.n_slots:
            self._last_start = np.full((obs.n_slots, 2), np.nan)
        env = _Obstacles(p.segs, p.seg_obj, p.obj_kind, p.n_segs, p.ring_xy, p.ring_off,
                         p.moving_centres, self._n_walls, self._first_moving)
        _mr2c_kernel(np.asarray(slots, dtype=np.int64), obs.physical_pose, env, self._rule,
                     self._last_start, out, quirk, guarded)
        self.quirk_count += int(quirk.sum())
        self.guard_count += int(guarded.sum())
        self._guarded = guarded
        return out

    def guarded(self) -> np.ndarray | None:
        """The stall guard's resets of the last :meth:`directions` call (see the module
        docstring)."""
        return self._guarded
