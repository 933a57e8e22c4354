"""The Thomas & Rosenberg (2019) P2R repulsive potential and its descent direction.

U(q) = Σ 1/d(q, o) over the PHYSICAL proximity objects o (docs/model.md#potential): every boundary
edge is its own object, every obstacle polygon is one object (its distance is the smallest over its
edges), and a moving obstacle is either its centre point (the authors' quirk,
docs/differences.md#moving-quirks) or its current polygon. Shared by the APF controller and the
R2G / SFR2G reset policies.

The descent direction ĝ comes in three modes:

``sampled`` (the authors', default)
    Of the 120 points ``q + 0.1·u(k·3°)`` that are legal (strictly inside the boundary, not
    strictly inside any obstacle), the one with the smallest U, comparing with ``<=`` so that the
    later k wins ties; ĝ = u(k·3°) (``apf_grad::compute_gradient``, pasumi@c942b8e src/apf_grad.cpp).
``analytic``
    ĝ = unit(−∇U) with the exact −∇U = Σ (q − o_i)/d_i³, o_i the nearest point of object i
    (OpenRDW ``ThomasAPF_Redirector.cs``).
``openrdw2``
    ĝ = unit(Σ (q − o_i)/d_i²); a boundary edge counts only when q is on its inner side
    (OpenRDW2 ``ThomasAPF_Redirector.cs``).

The sampled direction is a finite 0.1 m step, not a gradient estimate: where U bends strongly
within 0.1 m it can be far from −∇U. At random legal points of the paper's Exp 1 and Exp 2 rooms
the two differ by a median of 1.3–1.6°, but by more than 9–21° at one point in ten (near walls and
corners, and wherever the gradient is small). As the step shrinks the sampled choice converges to
the 3° candidate nearest −∇U.

The compiled kernels take a :class:`Field`: the object layout of :class:`FieldLayout` (built once
per environment) with one slot's segments ``segs`` (M, 4) and moving centres (K, 2) (see
:mod:`walker.geometry` for the conventions); :func:`descent_at` also takes the slot's rings
``ring_xy`` (R, 2) to test the candidates' legality. :func:`potential`, :func:`neg_gradient` and
:func:`descent_direction` wrap them for tests and plots.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from walker.geometry import closest_point_on_segment, is_legal
from walker.observation import EnvView
from walker.world import Environment, ObjectKind

__all__ = [
    "GRADIENT_MODES",
    "MOVING_MODES",
    "SAMPLED",
    "ANALYTIC",
    "OPENRDW2",
    "MOVING_CENTRE",
    "MOVING_POLYGON",
    "N_CANDIDATES",
    "CANDIDATE_STEP_M",
    "FieldLayout",
    "Field",
    "potential_at",
    "neg_gradient_at",
    "descent_at",
    "potential",
    "neg_gradient",
    "descent_direction",
]

SAMPLED = 0
ANALYTIC = 1
OPENRDW2 = 2
GRADIENT_MODES = {"sampled": SAMPLED, "analytic": ANALYTIC, "openrdw2": OPENRDW2}
"""Gradient mode names → kernel codes."""

MOVING_CENTRE = 0
MOVING_POLYGON = 1
MOVING_MODES = {"centre": MOVING_CENTRE, "polygon": MOVING_POLYGON}
"""How a moving obstacle enters U: its centre point (authors) or its current polygon."""

N_CANDIDATES = 120
"""Candidate directions of the sampled descent, at k·3° in the world frame (docs/model.md#potential)."""

CANDIDATE_STEP_M = 0.1
"""Distance of the sampled candidate points from the query point (docs/model.md#potential)."""

_WALL = ObjectKind.WALL
_MOVING = ObjectKind.MOVING
_PRUNE_EPS_M = 1e-9  # float slack of the exact edge pruning and legality shortcut in descent_at
_PRUNE_REL = 1e-12  # relative float slack of the candidate pruning in descent_at


@dataclass(frozen=True, eq=False)
class FieldLayout:
    """Where each proximity object's edges are, built once per environment.

    Attributes
    ----------
    obj_start : (n_obj + 1,) int64
        Object ``o`` owns ``segs[obj_start[o]:obj_start[o + 1]]``.
    obj_kind : (n_obj,) int64
        :class:`walker.world.ObjectKind` of each object.
    first_moving : int
        Index of the first moving object (moving object ``o`` has centre ``o - first_moving``).
    cand : (N_CANDIDATES, 2) float64
        Unit candidate directions ``u(2πk/N)`` of the sampled descent.
    """

    obj_start: np.ndarray
    obj_kind: np.ndarray
    first_moving: int
    cand: np.ndarray

    @classmethod
    def from_env(cls, env: Environment) -> FieldLayout:
        seg_obj = np.asarray(env.seg_obj)
        n_obj = env.n_objects
        if len(seg_obj) and np.any(np.diff(seg_obj) < 0):
            raise ValueError("segments must be grouped by proximity object in increasing order")
        start = np.searchsorted(seg_obj, np.arange(n_obj + 1), side="left").astype(np.int64)
        kinds = np.asarray(env.obj_kind, dtype=np.int64)
        moving = np.flatnonzero(kinds >= ObjectKind.MOVING)
        first_moving = int(moving[0]) if len(moving) else n_obj
        ang = 2.0 * math.pi * np.arange(N_CANDIDATES) / N_CANDIDATES
        cand = np.ascontiguousarray(np.column_stack([np.cos(ang), np.sin(ang)]))
        for a in (start, kinds, cand):
            a.setflags(write=False)
        return cls(obj_start=start, obj_kind=kinds, first_moving=first_moving, cand=cand)

    @property
    def n_objects(self) -> int:
        return len(self.obj_kind)

    def field(self, segs: np.ndarray, centres: np.ndarray, moving_mode: int) -> Field:
        """The :class:`Field` of one slot (its ``segs`` and moving ``centres``) in this layout."""
        return Field(segs=segs, obj_start=self.obj_start, obj_kind=self.obj_kind,
                     first_moving=self.first_moving, centres=centres, moving_mode=moving_mode)

    def scratch(self) -> tuple[np.ndarray, np.ndarray]:
        """Work arrays ``(iscr, fscr)`` for :func:`descent_at` (reuse them across calls)."""
        n = max(int(self.obj_start[-1]), self.n_objects, 1)
        return np.empty(2 * self.n_objects + 1, dtype=np.int64), np.empty((n, 12))


class Field(NamedTuple):
    """One slot's field as the compiled kernels take it: the objects U sums over (module notes).

    ``segs`` (M, 4) and ``centres`` (K, 2) are the slot's segments and moving obstacles' centres;
    ``obj_start``, ``obj_kind``, ``first_moving`` come from the environment's :class:`FieldLayout`;
    ``moving_mode`` is :data:`MOVING_CENTRE` or :data:`MOVING_POLYGON`.
    """

    segs: np.ndarray
    obj_start: np.ndarray
    obj_kind: np.ndarray
    first_moving: int
    centres: np.ndarray
    moving_mode: int


@njit(cache=True)
def _nearest_on_object(qx, qy, o, segs, obj_start, obj_kind, first_moving, centres, moving_mode):
    """Distance from q to object o and the nearest point (first edge on ties); the arrays of a
    :class:`Field`, which the callers take apart once, not per object."""
    if obj_kind[o] >= _MOVING and moving_mode == MOVING_CENTRE:
        cx = centres[o - first_moving, 0]
        cy = centres[o - first_moving, 1]
        return math.hypot(qx - cx, qy - cy), cx, cy
    best = np.inf
    bx = qx
    by = qy
    for i in range(obj_start[o], obj_start[o + 1]):
        ox, oy = closest_point_on_segment(qx, qy, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3])
        d = math.hypot(qx - ox, qy - oy)
        if d < best:
            best = d
            bx = ox
            by = oy
    return best, bx, by


@njit(cache=True)
def potential_at(qx, qy, field):
    """U(q) = Σ_objects 1/d(q, object) (inf when q lies on an object)."""
    segs, obj_start, obj_kind, first_moving, centres, moving_mode = field
    u = 0.0
    for o in range(obj_kind.shape[0]):
        d, _, _ = _nearest_on_object(qx, qy, o, segs, obj_start, obj_kind, first_moving, centres,
                                     moving_mode)
        if d == 0.0:
            return np.inf
        u += 1.0 / d
    return u


@njit(cache=True)
def neg_gradient_at(qx, qy, field, power, inner_side_only):
    """Σ_objects (q − o)/d^power, o the nearest point of each object (not normalised).

    ``power`` 3 gives the exact −∇U (analytic mode); any other value weighs by 1/d² instead, which
    with ``inner_side_only`` (a boundary edge counts only when q is on its free side) is the
    OpenRDW2 direction. Objects at distance 0 are skipped.
    """
    segs, obj_start, obj_kind, first_moving, centres, moving_mode = field
    gx = 0.0
    gy = 0.0
    for o in range(obj_kind.shape[0]):
        d, ox, oy = _nearest_on_object(qx, qy, o, segs, obj_start, obj_kind, first_moving,
                                       centres, moving_mode)
        if d == 0.0:
            continue
        if inner_side_only and obj_kind[o] == _WALL:
            i = obj_start[o]
            # segments keep free space on their left: the inward normal is the left normal
            nx = -(segs[i, 3] - segs[i, 1])
            ny = segs[i, 2] - segs[i, 0]
            if nx * (qx - ox) + ny * (qy - oy) <= 0.0:
                continue
        w = 1.0 / (d * d * d) if power == 3 else 1.0 / (d * d)
        gx += (qx - ox) * w
        gy += (qy - oy) * w
    return gx, gy


@njit(cache=True)
def _unit(x, y):
    n = math.hypot(x, y)
    if n == 0.0:
        return 0.0, 0.0
    return x / n, y / n


@njit(cache=True)
def descent_at(px, py, field, ring_xy, ring_off, n_rings, mode, cand, step, iscr, fscr):
    """Descent direction ĝ of U at p: ``(gx, gy, k)`` (docs/model.md#potential).

    ``field``: the slot's :class:`Field`; ``ring_xy``, ``ring_off``, ``n_rings``: its rings (the
    legality test of the candidates, :func:`walker.geometry.is_legal`); ``mode``: a
    :data:`GRADIENT_MODES` code; ``cand``, ``step``: the sampled candidates' unit directions
    (:attr:`FieldLayout.cand`) and distance (:data:`CANDIDATE_STEP_M`).

    ``k`` is the chosen candidate in ``sampled`` mode (−1 otherwise, and −1 when no candidate
    was legal: then the analytic direction is returned; the authors' code would abort).
    ``(0, 0)`` when the direction is undefined (a zero gradient). ``iscr``, ``fscr`` are work
    arrays from :meth:`FieldLayout.scratch`.

    The sampled mode returns the candidate of smallest U (later k on exact ties) without
    evaluating every edge at every candidate:

    * an obstacle edge farther from p than the obstacle's nearest edge plus 2·step cannot be the
      nearest edge for any candidate;
    * an edge whose perpendicular foot stays inside it for every candidate has the distance
      |s₀ + step·(n·u_k)| (no square root);
    * objects are summed nearest first, and a candidate stops as soon as its partial sum plus a
      lower bound of the remaining terms (linear in the candidate direction, see below) exceeds
      the best U so far by more than a relative 1e-12; the candidate nearest the analytic
      direction is evaluated first;
    * when p is more than ``step`` from every edge, every candidate is as legal as p itself.
    """
    if mode != SAMPLED:
        if mode == ANALYTIC:
            gx, gy = neg_gradient_at(px, py, field, 3, False)
        else:
            gx, gy = neg_gradient_at(px, py, field, 2, True)
        ux, uy = _unit(gx, gy)
        return ux, uy, -1
    segs, obj_start, obj_kind, first_moving, centres, moving_mode = field
    n_obj = obj_kind.shape[0]
    n_cand = cand.shape[0]
    # iscr: [0, n_obj] kept-edge offsets per object, [n_obj + 1, 2·n_obj] objects nearest first
    # fscr rows: kept edges (cols 0-4 parameters, 5 kind); per object o: col 6 d0, 8-9 the unit
    # normal away from it; per sorted position j: cols 7, 10-11 the bound of the later terms
    clear = np.inf
    gx = 0.0
    gy = 0.0
    m = 0
    for o in range(n_obj):
        iscr[o] = m
        i0 = obj_start[o]
        i1 = obj_start[o + 1]
        centre = obj_kind[o] >= _MOVING and moving_mode == MOVING_CENTRE
        dmin = np.inf
        ox = px
        oy = py
        for i in range(i0, i1):
            qx, qy = closest_point_on_segment(px, py, segs[i, 0], segs[i, 1], segs[i, 2],
                                              segs[i, 3])
            d = math.sqrt((px - qx) * (px - qx) + (py - qy) * (py - qy))
            fscr[i, 7] = d  # edge distance (overwritten below by the per-object suffix bound)
            if d < dmin:
                dmin = d
                ox = qx
                oy = qy
        if dmin < clear:
            clear = dmin
        if centre:
            c = o - first_moving
            ox = centres[c, 0]
            oy = centres[c, 1]
            dmin = math.sqrt((px - ox) * (px - ox) + (py - oy) * (py - oy))
        else:
            # keep only the edges that can be nearest for some candidate, prepared for p
            lim = dmin + 2.0 * step + _PRUNE_EPS_M
            for i in range(i0, i1):
                if fscr[i, 7] > lim:
                    continue
                ax = segs[i, 0]
                ay = segs[i, 1]
                ex = segs[i, 2] - ax
                ey = segs[i, 3] - ay
                ll = ex * ex + ey * ey
                wx = px - ax
                wy = py - ay
                linear = False
                if ll > 0.0:
                    el = math.sqrt(ll)
                    t0 = (wx * ex + wy * ey) / ll
                    dt = step / el
                    linear = t0 - dt > _PRUNE_EPS_M and t0 + dt < 1.0 - _PRUNE_EPS_M
                    if linear:
                        nx = -ey / el
                        ny = ex / el
                        fscr[m, 0] = nx * wx + ny * wy
                        fscr[m, 1] = nx * step
                        fscr[m, 2] = ny * step
                        fscr[m, 5] = 0.0
                    else:
                        fscr[m, 4] = 1.0 / ll
                else:
                    fscr[m, 4] = 0.0
                if not linear:
                    fscr[m, 0] = wx
                    fscr[m, 1] = wy
                    fscr[m, 2] = ex
                    fscr[m, 3] = ey
                    fscr[m, 5] = 1.0
                m += 1
        fscr[o, 6] = dmin
        fscr[o, 8] = 0.0
        fscr[o, 9] = 0.0
        if dmin > 0.0:
            fscr[o, 8] = (px - ox) / dmin
            fscr[o, 9] = (py - oy) / dmin
            w = 1.0 / (dmin * dmin * dmin)
            gx += (px - ox) * w
            gy += (py - oy) * w
    iscr[n_obj] = m
    base = n_obj + 1
    for j in range(n_obj):  # objects nearest first (stable insertion sort; a handful)
        jj = j
        while jj > 0 and fscr[iscr[base + jj - 1], 6] > fscr[j, 6]:
            iscr[base + jj] = iscr[base + jj - 1]
            jj -= 1
        iscr[base + jj] = j
    # Lower bound of the terms after position j at candidate u: A_j − G_j·u (fscr[j, 7, 10, 11]).
    # With n = unit(p − nearest point), d(q) <= d0 + step·(u·n) + step²/(2(d0 − step)) =: D
    # (the nearest edge's distance is 1-Lipschitz with curvature <= 1/(d0 − step)), and the
    # tangent of the convex 1/x at D̄ = d0 + step²/(2(d0 − step)) gives
    # 1/d(q) >= 1/D >= 1/D̄ − step·(u·n)/D̄². Within step of an object: 1/(d0 + step).
    acc = 0.0
    accx = 0.0
    accy = 0.0
    for j in range(n_obj - 1, -1, -1):
        fscr[j, 7] = acc
        fscr[j, 10] = accx
        fscr[j, 11] = accy
        o = iscr[base + j]
        d0 = fscr[o, 6]
        if d0 > 2.0 * step:
            db = d0 + step * step / (2.0 * (d0 - step))
            acc += 1.0 / db
            accx += step * fscr[o, 8] / (db * db)
            accy += step * fscr[o, 9] / (db * db)
        else:
            acc += 1.0 / (d0 + step)
    shortcut = clear > step + _PRUNE_EPS_M
    p_legal = is_legal(px, py, ring_xy, ring_off, n_rings) if shortcut else False
    k0 = 0
    if gx != 0.0 or gy != 0.0:
        k0 = int(round(math.atan2(gy, gx) / (2.0 * math.pi) * n_cand)) % n_cand
    best = np.inf
    best_k = -1
    for idx in range(n_cand):
        k = k0 + idx
        if k >= n_cand:
            k -= n_cand
        cx = cand[k, 0]
        cy = cand[k, 1]
        if shortcut:
            if not p_legal:
                break
        elif not is_legal(px + step * cx, py + step * cy, ring_xy, ring_off, n_rings):
            continue
        limit = best * (1.0 + _PRUNE_REL)
        u = 0.0
        pruned = False
        for j in range(n_obj):
            o = iscr[base + j]
            if obj_kind[o] >= _MOVING and moving_mode == MOVING_CENTRE:
                c = o - first_moving
                wx = px + step * cx - centres[c, 0]
                wy = py + step * cy - centres[c, 1]
                d = math.sqrt(wx * wx + wy * wy)
            else:
                d = np.inf
                for r in range(iscr[o], iscr[o + 1]):
                    if fscr[r, 5] == 0.0:
                        e = abs(fscr[r, 0] + fscr[r, 1] * cx + fscr[r, 2] * cy)
                    else:
                        wx = fscr[r, 0] + step * cx
                        wy = fscr[r, 1] + step * cy
                        t = (wx * fscr[r, 2] + wy * fscr[r, 3]) * fscr[r, 4]
                        if t < 0.0:
                            t = 0.0
                        elif t > 1.0:
                            t = 1.0
                        wx -= t * fscr[r, 2]
                        wy -= t * fscr[r, 3]
                        e = math.sqrt(wx * wx + wy * wy)
                    if e < d:
                        d = e
            if d == 0.0:
                u = np.inf
                break
            u += 1.0 / d
            if u + fscr[j, 7] - fscr[j, 10] * cx - fscr[j, 11] * cy > limit:
                pruned = True
                break
        if pruned:
            continue
        if u < best or (u == best and k > best_k):
            best = u
            best_k = k
    if best_k >= 0:
        return cand[best_k, 0], cand[best_k, 1], best_k
    ux, uy = _unit(gx, gy)
    return ux, uy, -1


# --- Python wrappers (tests, plots) --------------------------------------------------------------
def _slot_arrays(env: Environment | EnvView, slot: int):
    if isinstance(env, EnvView):
        return (env.env, np.ascontiguousarray(env.segs[slot]),
                np.ascontiguousarray(env.ring_xy[slot]),
                np.ascontiguousarray(env.moving_centres[slot]))
    centres = np.array([m.trajectory[0] if m.trajectory is not None else (0.0, 0.0)
                        for m in env.moving_obstacles], dtype=np.float64).reshape(-1, 2)
    return env, env.segs, env.ring_xy, centres


def _field(env: Environment, segs: np.ndarray, centres: np.ndarray, moving: str) -> Field:
    return FieldLayout.from_env(env).field(segs, centres, _code(MOVING_MODES, moving, "moving"))


def _code(table: dict[str, int], value: str, what: str) -> int:
    try:
        return table[value]
    except KeyError:
        raise ValueError(f"{what} must be one of {', '.join(map(repr, table))}, "
                         f"got {value!r}") from None


def potential(env: Environment | EnvView, q, *, moving: str = "centre", slot: int = 0) -> float:
    """U(q) over the objects of ``env`` (an Environment: moving obstacles at their first point).

    >>> from walker.types import EnvironmentSpec
    >>> room = Environment(EnvironmentSpec(boundary=np.array([[-5., -5], [5, -5], [5, 5], [-5, 5]])))
    >>> round(potential(room, (0.0, 0.0)), 12)  # four walls at 5 m
    0.8
    """
    e, segs, _, centres = _slot_arrays(env, slot)
    field = _field(e, segs, centres, moving)
    return float(potential_at(float(q[0]), float(q[1]), field))


def neg_gradient(env: Environment | EnvView, q, *, moving: str = "centre",
                 slot: int = 0) -> np.ndarray:
    """The exact −∇U(q) = Σ (q − o_i)/d_i³ (not normalised), shape (2,)."""
    e, segs, _, centres = _slot_arrays(env, slot)
    gx, gy = neg_gradient_at(float(q[0]), float(q[1]), _field(e, segs, centres, moving), 3, False)
    return np.array([gx, gy])


def descent_direction(env: Environment | EnvView, q, *, mode: str = "sampled",
                      moving: str = "centre", slot: int = 0,
                      return_index: bool = False):
    """Unit descent direction ĝ at q, shape (2,) (with ``return_index``: ``(ĝ, k)``).

    ``k`` is the chosen sampled candidate (direction k·3°), −1 in the other modes.

    >>> from walker.types import EnvironmentSpec
    >>> room = Environment(EnvironmentSpec(boundary=np.array([[-5., -5], [5, -5], [5, 5], [-5, 5]])))
    >>> g, k = descent_direction(room, (3.0, 0.0), return_index=True)
    >>> k, g.round(12).tolist()
    (60, [-1.0, 0.0])
    """
    e, segs, rings, centres = _slot_arrays(env, slot)
    lay = FieldLayout.from_env(e)
    iscr, fscr = lay.scratch()
    field = lay.field(segs, centres, _code(MOVING_MODES, moving, "moving"))
    gx, gy, k = descent_at(float(q[0]), float(q[1]), field, rings, e.ring_off, e.n_rings,
                           _code(GRADIENT_MODES, mode, "mode"), lay.cand, CANDIDATE_STEP_M, iscr,
                           fscr)
    g = np.array([gx, gy])
    return (g, int(k)) if return_index else g
