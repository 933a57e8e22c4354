"""Visibility-polygon redirection (Vis-Poly, Williams, Bera & Manocha 2021), as the authors coded it.

Every normal-mode frame the user's visibility polygon is computed in both environments and cut into
slices around the user (docs/model.md#visibility, :mod:`walker.geometry.visibility`). The virtual
slice the user faces is matched by area with a physical slice the user can turn to, and the user is
steered toward that physical slice (docs/model.md#vispoly). The per-frame work for the whole batch
is one compiled kernel, :func:`vispoly_kernel`; :func:`explain_frame` exposes one frame's decision
(the polygons, the chosen slices, the steering direction) for pictures and for exploring.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from walker.controllers.base import BaseController, param_table
from walker.controllers.common import GainArrays, KernelCall, ObservedArrays
from walker.defaults import (
    CURVATURE_RADIUS_M,
    MAX_ROTATION_GAIN,
    MAX_TRANSLATION_GAIN,
    MIN_ROTATION_GAIN,
    MIN_TRANSLATION_GAIN,
)
from walker.errors import ConfigError
from walker.geometry import signed_angle
from walker.geometry.float32 import (
    F32_MAX,
    curvature_rate_f32,
    rad_2_vec_f32,
    signed_angle_f32,
    triangle_area_f32,
)
from walker.geometry.visibility import (
    BISECTOR_MODES,
    COSINE_WINDOW,
    NARROW_MODES,
    SLICE_COLUMNS,
    max_vertices,
    slice_offset,
    slice_rows,
    slices_kernel,
    sort_rows,
    visibility_kernel_ws,
    visibility_workspace,
)
from walker.geometry.visindex import IndexArrays, IndexWorkspace, engine_index, engine_visibility
from walker.observation import EnvView, Gains, Observation, compiled_decide
from walker.params import Param
from walker.types import Pose
from walker.world import Environment, World

__all__ = ["VisPoly", "VisPolyParams", "VisPolyArrays", "PolygonScene", "vispoly_kernel",
           "decide_frame", "explain_frame", "FrameExplanation"]

TRANSLATION_MODES = ("forward", "matched")
"""Which physical/virtual slice pair sets the translation gain (docs/differences.md#vispoly)."""

ELIGIBILITY_MODES = ("inclusive", "strict")
"""How physical slices qualify as turn targets (docs/differences.md#vispoly)."""



class VisPolyParams(NamedTuple):
    """Vis-Poly's parameters as its kernels take them (:meth:`of` :attr:`VisPoly.PARAMS`)."""

    away_rotation_gain: float
    toward_rotation_gain: float
    min_translation_gain: float
    max_translation_gain: float
    curvature_rad_per_s: float
    """1/curvature_radius_m."""
    curvature_f32_rad_per_s: float
    """The authors' rate radians(360 / (2π·r)) in float32 (:func:`decide_frame_f32`)."""
    min_slice_angle_rad: float
    bisector: int
    """Index in :data:`walker.geometry.visibility.BISECTOR_MODES`."""
    narrow: int
    """Index in :data:`walker.geometry.visibility.NARROW_MODES`."""
    matched_translation: bool
    """``translation="matched"`` (else ``"forward"``)."""
    strict_eligibility: bool
    """``eligibility="strict"`` (else ``"inclusive"``)."""

    @classmethod
    def of(cls, p) -> VisPolyParams:
        """From resolved :attr:`VisPoly.PARAMS` values."""
        r = float(p["curvature_radius_m"])
        return cls(float(p["away_rotation_gain"]), float(p["toward_rotation_gain"]),
                   float(p["min_translation_gain"]), float(p["max_translation_gain"]), 1.0 / r,
                   float(curvature_rate_f32(r)), math.radians(float(p["min_slice_angle_deg"])),
                   BISECTOR_MODES.index(p["bisector"]), NARROW_MODES.index(p["narrow"]),
                   p["translation"] == "matched", p["eligibility"] == "strict")


# decide_frame's result vector: gains, then the chosen rows (-1: none)
_R_ROT, _R_TRANS, _R_CURV, _R_PHYS, _R_VIRT, _R_STEER_X, _R_STEER_Y = 0, 1, 2, 3, 4, 5, 6
_N_R = 7
_OFFSET, _AREA, _LENGTH, _BX, _BY = 6, 7, 8, 4, 5  # slices_kernel columns
_HALF_PI = 0.5 * math.pi


@njit(cache=True)
def _slices_f32(rows, m, x, y, heading):
    """Rewrite ``rows[:m]`` as the authors' ``slice`` computes them, in float32, and re-sort
    by offset (``include/visibility_polygon.h`` at 0109446, ``src/visibility_polygon.cpp`` at
    6efdca6): the outer vertices made observer-centred in float32 (``v − centre``), bisector
    ``normalize(p1 + (p2 − p1)·0.5)``, offset ``angle(rad_2_vec(heading), bisector)``, area
    ``geom::polygon_area`` of ``(p1, p2, (0, 0))``, mean length ``(|p1| + |p2|) / 2``. Values
    are float32 stored in float64; the sort is stable (their ``std::sort`` is an insertion sort
    up to 16 slices)."""
    f32 = np.float32
    cx = f32(x)
    cy = f32(y)
    hx, hy = rad_2_vec_f32(f32(heading))
    for r in range(m):
        p1x = f32(rows[r, 0]) - cx
        p1y = f32(rows[r, 1]) - cy
        p2x = f32(rows[r, 2]) - cx
        p2y = f32(rows[r, 3]) - cy
        mx = p1x + (p2x - p1x) * f32(0.5)
        my = p1y + (p2y - p1y) * f32(0.5)
        ll = math.sqrt(mx * mx + my * my)
        if ll != 0.0:
            mx = mx / ll
            my = my / ll
        rows[r, _BX] = mx
        rows[r, _BY] = my
        rows[r, _OFFSET] = abs(signed_angle_f32(hx, hy, mx, my))
        rows[r, _AREA] = triangle_area_f32(p1x, p1y, p2x, p2y)
        l1 = math.sqrt(p1x * p1x + p1y * p1y)
        l2 = math.sqrt(p2x * p2x + p2y * p2y)
        rows[r, _LENGTH] = (l1 + l2) / f32(2.0)
    sort_rows(rows, m, _OFFSET)


@njit(cache=True, inline="always")
def _begin(res, pm, vm):
    """Both decisions' start: ``res`` says no redirection and no rows; False when either side
    has no slice (then that is the decision)."""
    res[_R_ROT] = 1.0
    res[_R_TRANS] = 1.0
    res[_R_CURV] = 0.0
    res[_R_PHYS] = -1.0
    res[_R_VIRT] = -1.0
    res[_R_STEER_X] = 0.0
    res[_R_STEER_Y] = 0.0
    return pm > 0 and vm > 0


@njit(cache=True, inline="always")
def _steer(res, phys_row, virt_row, bx, by):
    """The chosen rows and the steering direction into ``res``."""
    res[_R_PHYS] = phys_row
    res[_R_VIRT] = virt_row
    res[_R_STEER_X] = bx
    res[_R_STEER_Y] = by


@njit(cache=True, inline="always")
def _rotation_gain(prm, dth, side):
    """A turning frame's gain: toward the steering direction's side (``side`` > 0: left) or away."""
    return prm.toward_rotation_gain if (dth > 0.0) == (side > 0.0) else prm.away_rotation_gain


@njit(cache=True)
def decide_frame_f32(ps, pm, vs, vm, px, py, theta_p, delta, prm, res):
    """:func:`decide_frame` as the authors' ``vis_poly_rdw::set_steer_target`` and
    ``set_gains`` compute it in float32 (``src/vis_poly_rdw.cpp`` at 6efdca6), on rows from
    :func:`_slices_f32`: eligibility ``offset <= π/2`` (their only mode), ``|A_V − A|`` in
    float32 (the first smallest wins), the side of ``normalize((p + b) − p)`` from their float32
    ``signed_angle`` (0, also for angles too small for acosf, counts as left), translation
    ``clamp(ℓ_P[0] / ℓ_V[0])`` in float32, curvature ``radians(360 / (2π·r))`` in float32."""
    f32 = np.float32
    if not _begin(res, pm, vm):
        return
    area_v = f32(vs[0, _AREA])
    half_pi = f32(math.pi) * f32(0.5)
    gate = f32(ps[0, _OFFSET]) <= half_pi
    best = -1
    best_diff = F32_MAX
    for r in range(pm):
        if gate and abs(f32(ps[r, _OFFSET])) > half_pi:
            break
        d = abs(area_v - f32(ps[r, _AREA]))
        if d < best_diff:
            best, best_diff = r, d
    if best < 0:
        return
    bx = f32(ps[best, _BX])
    by = f32(ps[best, _BY])
    _steer(res, best, 0, bx, by)
    cx = f32(px)
    cy = f32(py)
    tx = (cx + bx) - cx
    ty = (cy + by) - cy
    ll = math.sqrt(tx * tx + ty * ty)
    if ll != 0.0:
        tx = tx / ll
        ty = ty / ll
    ux, uy = rad_2_vec_f32(f32(theta_p))
    side = -1.0 if signed_angle_f32(ux, uy, tx, ty) < 0.0 else 1.0
    dth = delta[2]
    if dth != 0.0:
        res[_R_ROT] = f32(_rotation_gain(prm, dth, side))
    elif delta[0] != 0.0 or delta[1] != 0.0:
        res[_R_CURV] = side * prm.curvature_f32_rad_per_s
        g = f32(ps[0, _LENGTH]) / f32(vs[0, _LENGTH])
        lo = f32(prm.min_translation_gain)
        hi = f32(prm.max_translation_gain)
        if not g > lo:  # math::clamp = min(max(g, lo), hi) with their ternaries
            g = lo
        if not g < hi:
            g = hi
        res[_R_TRANS] = g


@njit(cache=True, inline="always")
def _least_offset(rows, m, hx, hy):
    """The row of least offset, the first of equal ones (row 0 of rows sorted stably by offset);
    offsets are computed only for rows whose cosine is within the window of the largest."""
    cmax = -math.inf
    for r in range(m):
        c = hx * rows[r, _BX] + hy * rows[r, _BY]
        if c > cmax:
            cmax = c
    k = 0
    best = math.inf
    for r in range(m):
        if hx * rows[r, _BX] + hy * rows[r, _BY] >= cmax - COSINE_WINDOW:
            o = slice_offset(rows, r, hx, hy)
            if o < best:
                k, best = r, o
    return k


@njit(cache=True, inline="always")
def _eligible(rows, r, hx, hy, strict):
    """offset < π/2 (strict) or <= π/2, deciding by the cosine where it can."""
    c = hx * rows[r, _BX] + hy * rows[r, _BY]
    if c > COSINE_WINDOW:
        return True
    if c < -COSINE_WINDOW:
        return False
    o = slice_offset(rows, r, hx, hy)
    return (o < _HALF_PI) if strict else (o <= _HALF_PI)


@njit(cache=True, inline="always")
def _matching_slice(ps, pm, area_v, hx, hy, strict, eligible_only):
    """The physical row whose area is nearest ``area_v`` (then the least offset, then the first
    row) among the eligible ones or all; −1 if there is none."""
    best = -1
    best_diff = math.inf
    for r in range(pm):
        if eligible_only and not _eligible(ps, r, hx, hy, strict):
            continue
        d = abs(ps[r, _AREA] - area_v)
        if d < best_diff or (d == best_diff and slice_offset(ps, r, hx, hy)
                             < slice_offset(ps, best, hx, hy)):
            best, best_diff = r, d
    return best


@njit(cache=True)
def decide_frame(ps, pm, vs, vm, theta_p, theta_v, delta, prm, res):
    """One slot's Vis-Poly decision from its slice rows (docs/model.md#vispoly).

    ``ps[:pm]`` / ``vs[:vm]`` are the physical / virtual slices as :func:`slices_kernel` (sorted
    by offset to the respective heading) or :func:`slice_rows` (scan order, offsets possibly left
    out) writes them, for the physical / virtual headings ``theta_p`` / ``theta_v``: the decision
    is the same for all of them, ties being broken as in the sorted order (least offset, then
    first row). ``delta`` is the virtual ``(dx, dy, dθ)`` of the frame. Writes ``res`` (see the
    ``_R_*`` layout): the three gains, the matched physical and active virtual row (−1 if none)
    and the unit steering direction. No slice on either side: no redirection.
    """
    if not _begin(res, pm, vm):
        return
    phx, phy = math.cos(theta_p), math.sin(theta_p)
    # active virtual slice: the one most aligned with the virtual heading
    v0 = _least_offset(vs, vm, math.cos(theta_v), math.sin(theta_v))
    area_v = vs[v0, _AREA]
    # eligible physical slices: offset within 90° (inclusive by default); if none is, all are;
    # the least area difference wins, then the least offset, then the first row
    strict = prm.strict_eligibility
    best = _matching_slice(ps, pm, area_v, phx, phy, strict, True)
    if best < 0:
        best = _matching_slice(ps, pm, area_v, phx, phy, strict, False)
    bx = ps[best, _BX]
    by = ps[best, _BY]
    _steer(res, best, v0, bx, by)
    # side of the steering direction relative to the physical heading; exactly ahead = left
    side = -1.0 if signed_angle(phx, phy, bx, by) < 0.0 else 1.0
    dth = delta[2]
    if dth != 0.0:  # turning frame: rotation gain only (docs/model.md#gains)
        res[_R_ROT] = _rotation_gain(prm, dth, side)
    elif delta[0] != 0.0 or delta[1] != 0.0:  # walking frame: full curvature + translation
        res[_R_CURV] = side * prm.curvature_rad_per_s
        if prm.matched_translation:
            lp, lv = ps[best, _LENGTH], vs[v0, _LENGTH]
        else:
            lp, lv = ps[_least_offset(ps, pm, phx, phy), _LENGTH], vs[v0, _LENGTH]
        hi = prm.max_translation_gain
        g = lp / lv if lv > 0.0 else hi
        res[_R_TRANS] = min(max(g, prm.min_translation_gain), hi)


class PolygonScene(NamedTuple):
    """One environment for :func:`vispoly_kernel`: ``segs`` (B, M, 4) with the first ``n`` used
    and the first ``n_static`` static (moving obstacles at their current place), its index and
    workspace (:func:`walker.geometry.visindex.engine_index`; queried only when the kernel's
    switch for it is True), and caller-owned scratch: the sweep's workspace ``fw``, ``iw``, the
    polygon ``ring`` and the slice ``rows``."""

    segs: np.ndarray
    n: int
    n_static: int
    ix: IndexArrays
    ws: IndexWorkspace
    fw: np.ndarray
    iw: np.ndarray
    ring: np.ndarray
    rows: np.ndarray


class VisPolyArrays(NamedTuple):
    """:func:`vispoly_kernel`'s arrays; ``res`` is the ``_R_*`` scratch of one decision."""

    obs: ObservedArrays
    physical: PolygonScene
    virtual: PolygonScene
    res: np.ndarray
    gains: GainArrays


@njit(cache=True, inline="always")
def _polygon(x, y, segs, n, n_static, use, ix, ws, fw, iw, ring):
    """The visibility polygon of ``(x, y)`` among ``segs[:n]`` (the first ``n_static`` static)
    into ``ring``; its vertex count (≤ 0: none). Through the index ``ix``, ``ws`` if ``use``,
    else the sweep with its workspace ``fw``, ``iw`` (the same ring)."""
    # `use is not None` is decided at compile time when use is None (inlined, the test is on
    # vispoly_kernel's own argument): small worlds then compile neither branch of the engine
    if use is not None and use:
        return engine_visibility(x, y, use, ix, ws, segs, n, n_static, ring, fw, iw)
    # the sweep, without handing the index tuples on (a measurable cost per call)
    return visibility_kernel_ws(x, y, segs, n, n_static, ring, fw, iw)


@njit(cache=True, inline="always")
def _slices(ring, k, x, y, heading, prm, f32, rows):
    """The slice rows of the polygon ``ring[:k]`` seen from ``(x, y)`` facing ``heading`` into
    ``rows``; their number (0 without a polygon)."""
    if k <= 0:  # outside the free space (cannot happen for a legal pose) or ring overflow
        return 0
    if f32 is not None and f32:  # the authors' float32 rows, re-sorted from the float64 order
        m = slices_kernel(ring, k, x, y, heading, prm.bisector, prm.narrow,
                          prm.min_slice_angle_rad, rows)
        _slices_f32(rows, m, x, y, heading)
        return m
    # decide_frame needs neither sorted rows nor every offset (it breaks ties as the sorted
    # order would and computes the offsets the cosines cannot decide)
    return slice_rows(ring, k, x, y, heading, prm.bisector, prm.narrow, prm.min_slice_angle_rad,
                      rows, True)


@njit(cache=True)
def vispoly_kernel(a, prm, f32, puse, vuse):
    """Vis-Poly's gains for every slot with ``decide[b]``; other slots are left untouched.

    ``a`` is a :class:`VisPolyArrays`: the observation's pre-update poses and virtual entry
    deltas, each environment's :class:`PolygonScene`, the decision's scratch and the output
    gains; ``prm`` a :class:`VisPolyParams`. ``f32``: True computes the slices and gains in the
    authors' float32 (``simulation.arithmetic: authors``), None in float64 (None rather than
    False: numba prunes ``f32 is not None`` at compile time for a None-typed argument, so float64
    runs never compile the float32 code). ``puse`` / ``vuse`` switch each environment's polygons
    to :mod:`walker.geometry.visindex` (:func:`~walker.geometry.visindex.engine_index`: big
    worlds only, the same rings; ``None``: the sweeps, and the index's kernels are not compiled).
    """
    decide, _, phys, virt, delta = a.obs
    psegs, pn, pns, pix, pws, pfw, piw, pring, prows = a.physical
    vsegs, vn, vns, vix, vws, vfw, viw, vring, vrows = a.virtual
    res = a.res
    g_rot, g_trans, g_curv = a.gains
    for b in range(decide.shape[0]):
        if not decide[b]:
            continue
        px, py, ph = phys[b, 0], phys[b, 1], phys[b, 2]
        vx, vy, vh = virt[b, 0], virt[b, 1], virt[b, 2]
        k = _polygon(px, py, psegs[b], pn, pns, puse, pix, pws, pfw, piw, pring)
        pm = _slices(pring, k, px, py, ph, prm, f32, prows)
        k = _polygon(vx, vy, vsegs[b], vn, vns, vuse, vix, vws, vfw, viw, vring)
        vm = _slices(vring, k, vx, vy, vh, prm, f32, vrows)
        if f32 is not None and f32:  # pruned at compile time when None
            decide_frame_f32(prows, pm, vrows, vm, px, py, ph, delta[b], prm, res)
        else:
            decide_frame(prows, pm, vrows, vm, ph, vh, delta[b], prm, res)
        g_rot[b] = res[_R_ROT]
        g_trans[b] = res[_R_TRANS]
        g_curv[b] = res[_R_CURV]


class VisPolyState(NamedTuple):
    """:func:`vispoly_kernel`'s arguments, for :func:`walker.observation.compiled_decide`."""

    arrays: VisPolyArrays
    prm: VisPolyParams
    f32: bool | None
    puse: bool | None
    vuse: bool | None


@overload(compiled_decide)
def _compiled_decide(state):
    if isinstance(state, types.BaseNamedTuple) and state.instance_class is VisPolyState:
        def impl(state):
            vispoly_kernel(state.arrays, state.prm, state.f32, state.puse, state.vuse)
        return impl
    return None


class _Scratch:
    """Per-environment buffers of the kernel, sized once for the worst case (no per-frame alloc).

    Environments with many static edges query through :mod:`walker.geometry.visindex`
    (:func:`~walker.geometry.visindex.engine_index`); the sweep's workspace is then not needed.
    """

    def __init__(self, env: Environment, n: int, *, use_index: bool | None = None) -> None:
        n_static = env.n_static_segs
        self.use, self.ix, self.ws = engine_index(env, n, use=use_index, workspace=True)
        self.fw, self.iw = ((np.empty((15, 1)), np.empty((13, 1), dtype=np.int64)) if self.use
                            else visibility_workspace(n, n_static))
        cap = max(int(max_vertices(n, n_static)), 1)
        self.ring = np.empty((cap, 2))
        self.rows = np.empty((cap, SLICE_COLUMNS))

    def scene(self, view: EnvView) -> PolygonScene:
        """The kernel's view of the environment ``view`` with these buffers."""
        return PolygonScene(view.segs, view.n_segs, view.n_static_segs, self.ix, self.ws, self.fw,
                            self.iw, self.ring, self.rows)


class VisPoly(BaseController):
    """Visibility-polygon redirection (docs/model.md#vispoly), with the authors' code as the default.

    Each normal-mode frame, from the pre-update poses (docs/model.md#frame-loop):

    1. Visibility polygons of the user's centre in both environments (moving obstacles at their
       current place, the user's radius ignored) and their slices (docs/model.md#visibility), sorted
       by the offset of their bisector to the heading.
    2. Active virtual slice ``s_V`` = the virtual slice most aligned with the virtual heading.
    3. Eligible physical slices: offset ≤ 90° (``eligibility``); if none qualifies, all do.
       ``s_P`` = the eligible slice whose area is closest to ``s_V``'s (first in offset order on a
       tie). Steering direction ``v_o`` = ``s_P``'s bisector.
    4. Turning frame (``dθ ≠ 0``): rotation gain ``toward_rotation_gain`` if the user turns to the
       side of ``v_o`` (``v_o`` exactly ahead counts as left, docs/differences.md#vispoly), else
       ``away_rotation_gain``. Walking frame: full curvature ``1/curvature_radius_m`` rad/s toward
       ``v_o``'s side, and translation gain ``clamp(ℓ_P/ℓ_V)`` with ℓ the slices' mean lengths
       (``translation``). A frame with neither: no redirection. Vis-Poly always redirects: no
       threshold, no smoothing, no first-frame exception (pasumi@8273d1e src/vis_poly_rdw.cpp).

    Parameters
    ----------
    away_rotation_gain, toward_rotation_gain, min_translation_gain, max_translation_gain,
    curvature_radius_m, min_slice_angle_deg, bisector, narrow, translation, eligibility
        See :attr:`PARAMS`. The four string options select between the authors' code (default,
        which produced the paper's numbers) and the paper's text (docs/differences.md#vispoly):

        ============== =================================== =====================================
        parameter      default (authors' code)             paper text
        ============== =================================== =====================================
        bisector       ``midpoint`` of the outer edge      ``angular`` bisector
        translation    ``forward``: slices ahead of the    ``matched``: ℓ(s_P)/ℓ(s_V)
                       headings, ℓ(P[0])/ℓ(V[0])
        eligibility    ``inclusive``: offset ≤ 90°         ``strict``: offset < 90°
        narrow         ``drop`` slices narrower than 1°    ``merge`` them with the next vertex
        ============== =================================== =====================================
    """

    name = "vispoly"
    default_reset = "r2fd"
    authors_pose_cos = "float"  # their Vis-Poly build resolves user_state.cpp's cos to cosf
    ORDERED = (("min_translation_gain", "max_translation_gain"),)
    PARAMS = param_table(
        Param(name="away_rotation_gain", default=MIN_ROTATION_GAIN, kind=float, low=0.0, low_open=True,
              cite="docs/model.md#vispoly; paper §GetRedirectionGains",
              doc="rotation gain when turning away from v_o"),
        Param(name="toward_rotation_gain", default=MAX_ROTATION_GAIN, kind=float, low=0.0, low_open=True,
              cite="docs/model.md#vispoly; paper §GetRedirectionGains",
              doc="rotation gain when turning toward v_o"),
        Param(name="min_translation_gain", default=MIN_TRANSLATION_GAIN, kind=float, low=0.0,
              low_open=True, cite="docs/model.md#thresholds", doc="lower clamp of the slice-length ratio"),
        Param(name="max_translation_gain", default=MAX_TRANSLATION_GAIN, kind=float, low=0.0,
              low_open=True, cite="docs/model.md#thresholds", doc="upper clamp of the slice-length ratio"),
        Param(name="curvature_radius_m", default=CURVATURE_RADIUS_M, kind=float, low=0.0, low_open=True,
              unit="m", cite="docs/model.md#thresholds (7.5 m → 7.6394 °/s); docs/differences.md#vispoly",
              doc="curvature is always at full strength, 1/radius rad/s toward v_o"),
        Param(name="min_slice_angle_deg", default=1.0, kind=float, low=0.0, high=180.0,
              unit="deg", cite="docs/model.md#visibility (1°: pasumi@8273d1e src/visibility_polygon.cpp)",
              doc="slices this narrow or narrower are dropped or merged (see narrow)"),
        Param(name="bisector", default="midpoint", kind=str, choices=BISECTOR_MODES,
              cite="docs/model.md#visibility; docs/differences.md#vispoly",
              doc="'midpoint': direction to the outer edge's midpoint (code); 'angular' (paper)"),
        Param(name="narrow", default="drop", kind=str, choices=NARROW_MODES,
              cite="docs/model.md#visibility; docs/differences.md#vispoly",
              doc="'drop' narrow slices (code) or 'merge' them with the next vertex (paper)"),
        Param(name="translation", default="forward", kind=str, choices=TRANSLATION_MODES,
              cite="docs/model.md#vispoly; docs/differences.md#vispoly",
              doc="'forward': slices ahead of both headings (code); 'matched': s_P and s_V (paper)"),
        Param(name="eligibility", default="inclusive", kind=str, choices=ELIGIBILITY_MODES,
              cite="docs/model.md#vispoly; docs/differences.md#vispoly",
              doc="'inclusive': offset <= 90° (code); 'strict': offset < 90° (paper); either way "
                  "all slices qualify when none does"),
    )

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._prm = VisPolyParams.of(self.params)
        self._res = np.zeros(_N_R)
        self._scratch: tuple[_Scratch, _Scratch] | None = None
        self._f32: bool | None = None  # vispoly_kernel's f32: True, or None for float64
        self._call = KernelCall()

    def bind(self, world: World, n_slots: int) -> None:
        """Allocate the gain buffers and the visibility scratch for ``world``'s environments;
        with ``simulation.arithmetic: authors`` slice areas are compared in the authors' float32
        (docs/model.md#arithmetic)."""
        super().bind(world, n_slots)
        self._scratch = tuple(_Scratch(e, e.n_segs) for e in (world.physical, world.virtual))
        self._call = KernelCall()
        self._f32 = None
        if world.rules.authors_arithmetic:
            changed = [k for k in ("bisector", "narrow", "translation", "eligibility")
                       if self.params[k] != self.PARAMS[k].default]
            if changed:
                raise ConfigError(
                    f"controller {self.name!r}: simulation.arithmetic 'authors' computes the "
                    f"authors' code in their float32; {', '.join(changed)} other than the "
                    "default (their code) has no such counterpart (use arithmetic: float64)")
            self._f32 = True

    def decide(self, obs: Observation) -> Gains:
        """Gains for the slots with ``obs.decide`` (others keep their previous values)."""
        self._call(obs, self._kernel_call)
        return self.gains

    def _kernel_call(self, obs: Observation) -> tuple:
        s = self.compiled_state(obs)
        return vispoly_kernel, s.arrays, s.prm, s.f32, s.puse, s.vuse

    def compiled_state(self, obs: Observation) -> VisPolyState:
        """:func:`vispoly_kernel`'s arguments over ``obs`` (see
        :func:`walker.observation.compiled_decide`)."""
        if self._scratch is None or obs.n_slots != self.gains.rotation.shape[0]:
            raise ValueError(f"controller {self.name!r} is not bound to this observation's "
                             f"{obs.n_slots} slots; call bind(world, n_slots) first")
        sp, sv = self._scratch
        arrays = VisPolyArrays(ObservedArrays.of(obs), sp.scene(obs.physical),
                               sv.scene(obs.virtual), self._res, GainArrays.of(self.gains))
        return VisPolyState(arrays, self._prm, self._f32, sp.use, sv.use)


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class FrameExplanation:
    """One frame's Vis-Poly decision (what :func:`explain_frame` returns).

    ``physical_polygon`` / ``virtual_polygon`` (N, 2) are the CCW visibility rings (world
    coordinates); ``virtual_slice`` / ``physical_slice`` (3, 2) the triangles (observer, v_i,
    v_{i+1}) of ``s_V`` and ``s_P`` (None if there is none); ``steer_direction`` (2,) the unit
    physical steering vector ``v_o``; ``rotation_gain`` / ``translation_gain`` /
    ``curvature_rad_per_s`` the gains a turning-left frame (``dθ > 0``) and a walking frame
    would get.
    """

    physical_polygon: np.ndarray
    virtual_polygon: np.ndarray
    physical_slice: np.ndarray | None
    virtual_slice: np.ndarray | None
    steer_direction: np.ndarray
    rotation_gain: float
    translation_gain: float
    curvature_rad_per_s: float


def _pose_tuple(pose: Pose | tuple[float, float, float]) -> tuple[float, float, float]:
    if isinstance(pose, Pose):
        return (pose.x_m, pose.y_m, pose.heading_rad)
    x, y, h = pose
    return (float(x), float(y), float(h))


def explain_frame(world: World, physical_pose: Pose, virtual_pose: Pose, *,
                  physical_moving: np.ndarray | None = None,
                  virtual_moving: np.ndarray | None = None, **params: Any) -> FrameExplanation:
    """Vis-Poly's decision for one pair of poses, with the geometry behind it.

    ``physical_moving`` / ``virtual_moving`` (K, 2) place the moving obstacles (default: their
    first trajectory point); ``params`` override :attr:`VisPoly.PARAMS`. Uses the controller's
    own kernels, so the answer is the one a simulation frame would get.
    """
    ctrl = VisPoly(**params)
    obs = Observation.single(world, _pose_tuple(physical_pose), _pose_tuple(virtual_pose),
                             physical_moving=physical_moving, virtual_moving=virtual_moving)
    out = {}
    for key, view, pose in (("p", obs.physical, obs.physical_pose[0]),
                            ("v", obs.virtual, obs.virtual_pose[0])):
        s = _Scratch(view.env, view.n_segs)
        segs = np.ascontiguousarray(view.segs[0])
        k = engine_visibility(pose[0], pose[1], s.use, s.ix, s.ws, segs, view.n_segs,
                              view.n_static_segs, s.ring, s.fw, s.iw)
        if k <= 0:
            space = "physical" if key == "p" else "virtual"
            raise ValueError(f"pose {tuple(pose)} is not in the {space} free space")
        prm = ctrl._prm
        m = slices_kernel(s.ring, k, pose[0], pose[1], pose[2], prm.bisector, prm.narrow,
                          prm.min_slice_angle_rad, s.rows)
        out[key] = (s.ring[:k].copy(), s.rows[:m].copy(), pose)
    (pring, prows, ppose), (vring, vrows, vpose) = out["p"], out["v"]
    res = np.zeros(_N_R)

    def gains(delta):
        decide_frame(prows, len(prows), vrows, len(vrows), ppose[2], vpose[2],
                     np.asarray(delta, float), ctrl._prm, res)
        return res.copy()

    turn = gains((0.0, 0.0, 1e-3))
    walk = gains((math.cos(vpose[2]), math.sin(vpose[2]), 0.0))

    def triangle(rows, r, pose):
        if r < 0:
            return None
        return np.array([[pose[0], pose[1]], rows[r, 0:2], rows[r, 2:4]])

    return FrameExplanation(
        physical_polygon=pring, virtual_polygon=vring,
        physical_slice=triangle(prows, int(walk[_R_PHYS]), ppose),
        virtual_slice=triangle(vrows, int(walk[_R_VIRT]), vpose),
        steer_direction=walk[_R_STEER_X:_R_STEER_Y + 1].copy(),
        rotation_gain=float(turn[_R_ROT]), translation_gain=float(walk[_R_TRANS]),
        curvature_rad_per_s=float(walk[_R_CURV]),
    )
