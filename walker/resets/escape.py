"""The reset escape: a reset direction the user can walk in (docs/model.md#escape).

A reset policy chooses where the user should face when the reset ends; the engine then turns them
there. Policies reason about the room (the centre, the potential field, free distances) and can
choose a direction in which the user cannot take a single step: toward a wall they stand beside
(MR2C's "face the centre" in a non-convex room), into an obstacle corner, or along a wall that a
slight turn makes them hit. The first step after the reset is then undone, the next reset starts
at exactly the same pose, the policy chooses the same direction, and the trial never ends.

With the escape on (``simulation.reset_escape``, default) every direction a policy returns is
checked before the reset starts:

* *walkable*: from the user's position p, the points ``p + s·u`` for s up to
  :data:`~walker.defaults.ESCAPE_LOOKAHEAD_STEPS` of the user's largest steps, along u and along u
  turned by ±α (α: how far the heading can be off u when the first step is taken: one turn step
  of the last reset frame, which the controller redirects, plus one frame of curvature), keep the
  body (``contact: body``; static geometry) or the centre (``contact: centre``; all geometry) clear,
  and the segment to the farthest point crosses no edge;
* *not facing* (``walk_only=False``): for every physical object within the trigger distance, u
  points away from its nearest edge by at least sin α (its facing normal as the trigger uses it),
  so the trigger does not fire again as soon as the reset ends. The engine asks it of a policy
  that repeats itself: one that chooses by where the user stands
  (:attr:`walker.resets.ResetPolicy.repeats`), or a reset of a chain (each starting within the
  look-ahead of where the one before started) whose direction the chain has already taken
  (:data:`walker.defaults.ESCAPE_REPEAT_RAD`). For a policy that turns by the heading (the 2:1
  turn) a direction that merely faces an edge costs one more reset, which turns the user back;
  turning it away at once instead kept users just clear of a wall, which in sharp corners held
  them between two walls (docs/model.md#escape).

A direction that passes both is kept (most resets). Otherwise the nearest direction that does is
taken, trying the policy's direction turned by 1°, −1°, 2°, −2°, ... up to 180°; if none passes
both, the walkable one that points away from the nearby objects the most; if none is walkable (a
body squeezed between obstacles), the one with the largest clearance along the way.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from walker.defaults import (
    CURVATURE_RADIUS_M,
    ESCAPE_CLEARANCE_TOL_M,
    ESCAPE_LOOKAHEAD_STEPS,
    ESCAPE_SEARCH_STEP_RAD,
    MAX_TRANSLATION_GAIN,
)
from walker.geometry import facing_normal, point_segment_distance, segments_intersect

__all__ = ["EscapeRule", "escape_directions", "escape_margin_rad", "escape_lookahead_m"]

_SAMPLES = 4  # points checked along each of the three headings


def escape_lookahead_m(step_m: float) -> float:
    """How far along a direction the escape checks: ESCAPE_LOOKAHEAD_STEPS largest steps."""
    return ESCAPE_LOOKAHEAD_STEPS * MAX_TRANSLATION_GAIN * step_m


def escape_margin_rad(turn_step_rad: float, timestep_s: float, walk_speed_mps: float) -> float:
    """α: one turn step (the last, controller-redirected frame of a reset) plus one frame of
    curvature at full strength (the gains stay within the perceptual bounds)."""
    return turn_step_rad + walk_speed_mps * timestep_s / CURVATURE_RADIUS_M


@njit(cache=True)
def _min_clearance(px, py, ux, uy, ca, sa, segs, near, n_near, length):
    """Smallest clearance over the checked points along u, u⁺ and u⁻, and whether a segment to the
    farthest point of one of them crosses a near edge (returned as -1)."""
    worst = np.inf
    for j in range(3):
        if j == 0:
            dx, dy = ux, uy
        elif j == 1:
            dx, dy = ca * ux - sa * uy, sa * ux + ca * uy
        else:
            dx, dy = ca * ux + sa * uy, -sa * ux + ca * uy
        for k in range(1, _SAMPLES + 1):
            s = length * k / _SAMPLES
            qx = px + s * dx
            qy = py + s * dy
            for ii in range(n_near):
                i = near[ii]
                d = point_segment_distance(qx, qy, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3])
                if d < worst:
                    worst = d
        qx = px + length * dx
        qy = py + length * dy
        for ii in range(n_near):
            i = near[ii]
            if segments_intersect(px, py, qx, qy, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3]):
                return -1.0
    return worst


@njit(cache=True)
def _away(ux, uy, nrm, n_nrm):
    """How much u points away from the nearby objects: min of u·n (inf if there are none)."""
    best = np.inf
    for i in range(n_nrm):
        v = ux * nrm[i, 0] + uy * nrm[i, 1]
        if v < best:
            best = v
    return best


class EscapeRule(NamedTuple):
    """The escape's geometry and thresholds for one simulation (:func:`escape_directions`)."""

    n_walk: int
    """``segs[b, :n_walk]`` is the geometry the body (or centre) must keep ``need_m`` from."""
    n_segs: int
    """``segs[b, :n_segs]`` is all physical geometry (for the facing test)."""
    seg_obj: np.ndarray
    """Each edge's object."""
    n_objects: int
    need_m: float
    trigger_m: float
    corner_normal: bool
    length_m: float
    """The look-ahead (:func:`escape_lookahead_m`)."""
    margin_rad: float
    """The facing margin (:func:`escape_margin_rad`)."""


@njit(cache=True)
def escape_directions(slots, dirs, phys, segs, rule, walk_only, changed):
    """Replace, in place, each ``dirs[i]`` (slot ``slots[i]``) that fails the escape's checks
    (:class:`EscapeRule` ``rule``).

    With ``walk_only`` only the walkable check applies (a stalled reset under rules without the
    escape: the smallest change that ends the loop). ``changed[i]`` says whether the direction
    was replaced.
    """
    n_walk, n_segs, seg_obj, n_objects = rule.n_walk, rule.n_segs, rule.seg_obj, rule.n_objects
    need_m, trigger_m, corner_normal = rule.need_m, rule.trigger_m, rule.corner_normal
    length, margin = rule.length_m, rule.margin_rad
    n_steps = int(math.pi / ESCAPE_SEARCH_STEP_RAD + 0.5)
    ca = math.cos(margin)
    sa = math.sin(margin)
    reach = need_m + length + ESCAPE_CLEARANCE_TOL_M
    near = np.empty(n_walk, dtype=np.int64)
    obj_d = np.empty(n_objects)
    obj_s = np.empty(n_objects, dtype=np.int64)
    nrm = np.empty((n_objects, 2))
    for i in range(slots.shape[0]):
        b = slots[i]
        px = phys[b, 0]
        py = phys[b, 1]
        sb = segs[b]
        n_near = 0
        for j in range(n_walk):
            if point_segment_distance(px, py, sb[j, 0], sb[j, 1], sb[j, 2], sb[j, 3]) <= reach:
                near[n_near] = j
                n_near += 1
        for o in range(n_objects):
            obj_d[o] = np.inf
            obj_s[o] = -1
        for j in range(n_segs):
            d = point_segment_distance(px, py, sb[j, 0], sb[j, 1], sb[j, 2], sb[j, 3])
            o = seg_obj[j]
            if d < obj_d[o]:
                obj_d[o] = d
                obj_s[o] = j
        n_nrm = 0
        for o in range(n_objects):
            j = obj_s[o]
            if j >= 0 and obj_d[o] <= trigger_m:
                nx, ny = facing_normal(px, py, sb[j, 0], sb[j, 1], sb[j, 2], sb[j, 3],
                                       corner_normal)
                nrm[n_nrm, 0] = nx
                nrm[n_nrm, 1] = ny
                n_nrm += 1
        dx = dirs[i, 0]
        dy = dirs[i, 1]
        dn = math.hypot(dx, dy)
        if dn > 0.0:
            base = math.atan2(dy, dx)
        else:
            base = phys[b, 2] + math.pi
        best_soft = -np.inf
        soft_a = base
        best_clear = -np.inf
        clear_a = base
        found = False
        ok_a = base
        for k in range(2 * n_steps + 1):
            # 0, +1, -1, +2, -2, ... steps: the nearest directions first
            m = (k + 1) // 2
            a = base + (m if k % 2 == 1 else -m) * ESCAPE_SEARCH_STEP_RAD
            ux = math.cos(a)
            uy = math.sin(a)
            if k == 0 and dn > 0.0:
                ux = dx / dn
                uy = dy / dn
            c = _min_clearance(px, py, ux, uy, ca, sa, sb, near, n_near, length)
            walkable = c > need_m + ESCAPE_CLEARANCE_TOL_M
            if walkable:
                aw = _away(ux, uy, nrm, n_nrm)
                if walk_only or aw >= sa:
                    found = True
                    ok_a = a
                    break
                if aw > best_soft:
                    best_soft = aw
                    soft_a = a
            elif best_soft == -np.inf and c > best_clear:
                best_clear = c
                clear_a = a
        if found:
            if ok_a == base and dn > 0.0:
                changed[i] = False
                continue
            a = ok_a
        elif best_soft > -np.inf:
            a = soft_a
        else:
            a = clear_a
        changed[i] = True
        dirs[i, 0] = math.cos(a)
        dirs[i, 1] = math.sin(a)
