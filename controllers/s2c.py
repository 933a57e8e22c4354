"""Steer-to-centre (S2C, Hodgson & Bachmann 2013) in two readings.

``mode="pasumi"`` (default) is the S2C baseline of the Williams 2021 paper as the authors coded it
(pasumi@c942b8e src/s2c.cpp); ``mode="rdwt"`` is the "textbook" S2C of the Redirected Walking
Toolkit as OpenRDW runs it (OpenRDW ``SteerToRedirector.cs``, ``S2CRedirector.cs``). Both are in
docs/model.md#s2c, their differences in docs/differences.md#s2c-constants. The per-frame work for
the whole batch is one compiled kernel per mode (:func:`s2c_pasumi_kernel`, :func:`s2c_rdwt_kernel`).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from walker.controllers.base import BaseController, param_table
from walker.controllers.common import GainArrays, KernelCall, ObservedArrays
from walker.defaults import MIN_TRANSLATION_GAIN
from walker.geometry import signed_angle
from walker.observation import Gains, Observation, compiled_decide
from walker.params import Param
from walker.world import CENTER_CHOICES, World

__all__ = ["S2C", "s2c_pasumi_kernel", "s2c_rdwt_kernel"]

MODES = ("pasumi", "rdwt")
CENTERS = CENTER_CHOICES



class PasumiParams(NamedTuple):
    """``mode="pasumi"``'s parameters as :func:`s2c_pasumi_kernel` takes them (angles in rad,
    curvature in rad/s)."""

    cx: float
    cy: float
    bearing_threshold: float
    temp_target_distance_m: float
    rotation_gain_toward: float
    rotation_gain_away: float
    curvature: float
    dampening_bearing: float
    dampening_distance_m: float
    translation_gain_away: float


class RdwtParams(NamedTuple):
    """``mode="rdwt"``'s parameters as :func:`s2c_rdwt_kernel` takes them (angles in rad, rates in
    rad/s). With an orbit radius ``orbit_radius_m > 0`` the target is steer-to-orbit's (S2O,
    :class:`walker.controllers.s2o.S2O`) instead of the centre."""

    cx: float
    cy: float
    bearing_threshold: float
    temp_target_distance_m: float
    curvature_radius_m: float
    rotation_toward: float
    rotation_away: float
    curvature_cap: float
    rotation_cap: float
    movement_threshold_mps: float
    rotation_threshold: float
    smoothing_factor: float
    dampening_bearing: float
    dampening_distance_m: float
    dt: float
    """The world's timestep (s)."""
    orbit_radius_m: float
    orbit_inside: float
    """S2O: inside the orbit the target is this far around it from the user's side."""
    translation_gain_away: float
    tie: float
    tie_left: bool
    """A tie's temporary target goes left (else right)."""


class RdwtMemory(NamedTuple):
    """``mode="rdwt"``'s per-slot memory, updated in place: the smoothing memory ``phi_last``
    (B,) (injected rotation of the last injecting frame, rad, CCW) and each slot's temporary
    target ``temp_on`` (B,), ``temp_xy`` (B, 2) (physical frame)."""

    phi_last: np.ndarray
    temp_on: np.ndarray
    temp_xy: np.ndarray


@njit(cache=True, inline="always")
def _translation(hx, hy, gx, gy, away_gain):
    """The translation gain of a walking frame (docs/model.md#s2c-translation): ``away_gain``
    when the heading points away from the target (more than 90° off it), else 1."""
    return away_gain if hx * gx + hy * gy < 0.0 else 1.0


@njit(cache=True, inline="always")
def _position_heading(phys, b):
    """Slot ``b``'s physical position and unit heading ``(x, y, h_x, h_y)``."""
    return phys[b, 0], phys[b, 1], math.cos(phys[b, 2]), math.sin(phys[b, 2])


@njit(cache=True)
def s2c_pasumi_kernel(o, prm, out):
    """The authors' S2C (docs/model.md#s2c) for every slot with ``decide[b]``; others are untouched.

    ``o``: the :class:`~walker.controllers.common.ObservedArrays` (pre-update physical poses,
    virtual deltas); ``prm``: :class:`PasumiParams`; ``out``: the
    :class:`~walker.controllers.common.GainArrays` (physical/virtual; curvature rad/s, + = left).
    """
    decide, _, phys, _, delta = o
    g_rot, g_trans, g_curv = out
    cx = prm.cx
    cy = prm.cy
    for b in range(decide.shape[0]):
        if not decide[b]:
            continue
        px, py, hx, hy = _position_heading(phys, b)
        # 1.-2. target: the centre, or 5 m to the side when it is more than 160° off (rebuilt
        # every frame; antiparallel gives 0, so a centre exactly behind counts as ahead)
        a_c = signed_angle(hx, hy, cx - px, cy - py)
        if abs(a_c) > prm.bearing_threshold:
            dist = prm.temp_target_distance_m
            if a_c < 0.0:
                tx = px + dist * hy  # right normal (h_y, -h_x)
                ty = py - dist * hx
            else:
                tx = px - dist * hy  # left normal (-h_y, h_x)
                ty = py + dist * hx
        else:
            tx = cx
            ty = cy
        # 3. bearing and distance of the target
        beta = signed_angle(hx, hy, tx - px, ty - py)
        d_t = math.hypot(tx - px, ty - py)
        rot = 1.0
        trans = 1.0
        curv = 0.0
        dth = delta[b, 2]
        if dth != 0.0:
            # 4. turning frame: 1.35 toward the target, 0.81 away (β = 0 counts as left)
            left = beta >= 0.0
            toward = (dth > 0.0 and left) or (dth < 0.0 and not left)
            rot = prm.rotation_gain_toward if toward else prm.rotation_gain_away
        elif delta[b, 0] != 0.0 or delta[b, 1] != 0.0:
            # 5. walking frame: curvature toward the target, averaged linear dampening
            sign = -1.0 if beta < 0.0 else 1.0
            ab = abs(beta)
            h_f = ab / prm.dampening_bearing if ab < prm.dampening_bearing else 1.0
            r_f = d_t / prm.dampening_distance_m if d_t < prm.dampening_distance_m else 1.0
            curv = sign * prm.curvature * 0.5 * (h_f + r_f)
            trans = _translation(hx, hy, tx - px, ty - py, prm.translation_gain_away)
        g_rot[b] = rot
        g_trans[b] = trans
        g_curv[b] = curv


@njit(cache=True)
def _unsigned_angle(ax, ay, bx, by):
    """Unsigned angle between a and b in [0, π] (0 if either is zero); antiparallel gives π."""
    na = math.hypot(ax, ay)
    nb = math.hypot(bx, by)
    if na == 0.0 or nb == 0.0:
        return 0.0
    d = (ax * bx + ay * by) / (na * nb)
    return math.acos(min(1.0, max(-1.0, d)))


@njit(cache=True)
def _orbit_target(px, py, hx, hy, cx, cy, radius, near_angle):
    """Steer-to-orbit's target (S2ORedirector.cs): of the two points on the orbit of ``radius``
    around the centre where the user's tangent (or, inside the orbit, a ``near_angle`` offset)
    touches it, c + R·rotate(−û, ±α), the one with the smaller angle from the heading."""
    ux = cx - px
    uy = cy - py
    d = math.hypot(ux, uy)
    if d == 0.0:  # on the centre: any point of the orbit; take the one ahead
        return cx + radius * hx, cy + radius * hy
    alpha = near_angle if d < radius else math.acos(radius / d)
    bx = -ux / d
    by = -uy / d
    best = 4.0
    tx = cx
    ty = cy
    for sgn in (1.0, -1.0):
        ca = math.cos(sgn * alpha)
        sa = math.sin(sgn * alpha)
        qx = cx + radius * (ca * bx - sa * by)
        qy = cy + radius * (sa * bx + ca * by)
        a = _unsigned_angle(hx, hy, qx - px, qy - py)
        if a < best:
            best = a
            tx = qx
            ty = qy
    return tx, ty


@njit(cache=True)
def s2c_rdwt_kernel(o, prm, mem, out):
    """RDWT/OpenRDW S2C (docs/model.md#s2c) for every slot with ``decide[b]``.

    ``o``: the :class:`~walker.controllers.common.ObservedArrays` (pre-update physical poses,
    virtual deltas); ``prm``: :class:`RdwtParams`; ``mem``: :class:`RdwtMemory`, in place;
    ``out``: the :class:`~walker.controllers.common.GainArrays`.
    """
    decide, _, phys, _, delta = o
    phi_last, temp_on, temp_xy = mem
    g_rot, g_trans, g_curv = out
    cx = prm.cx
    cy = prm.cy
    dt = prm.dt
    alpha = prm.smoothing_factor
    toward_k = prm.rotation_toward
    away_k = prm.rotation_away
    g_max = 1.0 / (1.0 - toward_k)
    g_min = 1.0 / (1.0 + away_k)
    for b in range(decide.shape[0]):
        if not decide[b]:
            continue
        px, py, hx, hy = _position_heading(phys, b)
        if prm.orbit_radius_m > 0.0:
            tx, ty = _orbit_target(px, py, hx, hy, cx, cy, prm.orbit_radius_m, prm.orbit_inside)
        else:
            # target (S2CRedirector.cs): the centre, or a temporary target 4 m to the centre's
            # side, created once and kept fixed in the physical frame while the centre stays
            # >= 160° off
            ux = cx - px
            uy = cy - py
            if _unsigned_angle(hx, hy, ux, uy) >= prm.bearing_threshold:
                if not temp_on[b]:
                    dist = prm.temp_target_distance_m
                    side = signed_angle(hx, hy, ux, uy)
                    # exactly behind (antiparallel gives 0), or within the tie tolerance of it
                    if side == 0.0 or math.pi - abs(side) <= prm.tie:
                        side = 1.0 if prm.tie_left else -1.0
                    if side > 0.0:  # left; a tie goes right (CW) unless rdwt_tie_side: left
                        temp_xy[b, 0] = px - dist * hy
                        temp_xy[b, 1] = py + dist * hx
                    else:
                        temp_xy[b, 0] = px + dist * hy
                        temp_xy[b, 1] = py - dist * hx
                    temp_on[b] = True
                tx = temp_xy[b, 0]
                ty = temp_xy[b, 1]
            else:
                temp_on[b] = False
                tx = cx
                ty = cy
        gx = tx - px
        gy = ty - py
        steer = 1.0 if signed_angle(hx, hy, gx, gy) > 0.0 else -1.0  # physical turn side
        # proposals (SteerToRedirector.cs), from the frame's own motion
        r = delta[b, 2]
        d = math.hypot(delta[b, 0], delta[b, 1])
        kappa = 0.0
        if d / dt > prm.movement_threshold_mps:
            kappa = min(d / prm.curvature_radius_m, prm.curvature_cap * dt)
        rho = 0.0
        if abs(r) / dt >= prm.rotation_threshold and r != 0.0:
            toward = (r > 0.0) == (steer > 0.0)
            rho = min((toward_k if toward else away_k) * abs(r), prm.rotation_cap * dt)
        mag = max(rho, kappa)
        rot = 1.0
        curv = 0.0
        if mag > 0.0:
            # the injection turns the virtual heading against the desired physical turn
            phi = -steer * mag
            # dampening (step 7): sine of the bearing below 45°, linear distance below 1.25 m
            bearing = _unsigned_angle(hx, hy, gx, gy)
            if bearing <= prm.dampening_bearing:
                phi *= math.sin(0.5 * math.pi * bearing / prm.dampening_bearing)
            dist_g = math.hypot(gx, gy)
            if dist_g <= prm.dampening_distance_m:
                phi *= dist_g / prm.dampening_distance_m
            # smoothing (step 8), shared by rotation and curvature frames
            phi = (1.0 - alpha) * phi_last[b] + alpha * phi
            phi_last[b] = phi
            # conversion to physical/virtual gains (docs/model.md#s2c)
            if r != 0.0:
                den = r + phi
                if den * r <= 0.0:
                    rot = g_max
                else:
                    rot = min(max(r / den, g_min), g_max)
            elif d != 0.0:
                curv = -phi / dt
        g_rot[b] = rot
        g_trans[b] = (_translation(hx, hy, gx, gy, prm.translation_gain_away)
                      if r == 0.0 and d != 0.0 else 1.0)
        g_curv[b] = curv


class S2CPasumiState(NamedTuple):
    """:func:`s2c_pasumi_kernel`'s arguments, for :func:`walker.observation.compiled_decide`."""

    obs: ObservedArrays
    prm: PasumiParams
    gains: GainArrays


class S2CRdwtState(NamedTuple):
    """:func:`s2c_rdwt_kernel`'s arguments, for :func:`walker.observation.compiled_decide`."""

    obs: ObservedArrays
    prm: RdwtParams
    memory: RdwtMemory
    gains: GainArrays


@overload(compiled_decide)
def _compiled_decide(state):
    if isinstance(state, types.BaseNamedTuple):
        if state.instance_class is S2CPasumiState:
            def pasumi(state):
                s2c_pasumi_kernel(state.obs, state.prm, state.gains)
            return pasumi
        if state.instance_class is S2CRdwtState:
            def rdwt(state):
                s2c_rdwt_kernel(state.obs, state.prm, state.memory, state.gains)
            return rdwt
    return None


class S2C(BaseController):
    """Steer-to-centre, by default exactly as the Williams 2021 authors ran it (docs/model.md#s2c).

    ``mode="pasumi"`` (pasumi@c942b8e src/s2c.cpp), every normal-mode frame from the pre-update
    physical pose:

    1. ``α_c`` = signed angle from the heading to the centre (the authors' convention,
       docs/model.md#conventions: antiparallel gives 0, so a centre exactly behind counts as
       straight ahead).
    2. If ``|α_c| > bearing_threshold_deg`` the target is ``temp_target_distance_m`` to the side of
       the centre (right normal if ``α_c < 0``, else left), rebuilt from the pose every frame;
       otherwise the centre.
    3. Turning frame: rotation gain ``rotation_gain_toward`` when the turn goes toward the target's
       side (``β ≥ 0`` counts as left), else ``rotation_gain_away``; no dampening.
    4. Walking frame: curvature ``curvature_deg_per_s·(H + R)/2`` toward the target's side, with
       ``H = min(|β|/dampening_bearing_deg, 1)`` and ``R = min(D/dampening_distance_m, 1)``.
    5. Never a translation gain; a frame with ``dθ ≠ 0`` uses the rotation branch only (docs/model.md#gains).

    ``mode="rdwt"`` (docs/differences.md#openrdw): every frame both a rotation and
    a curvature proposal are made from the frame's motion (``r = dθ``, ``d = |Δp|``):
    ``κ = min(d/R, cap_κ·dt)`` if ``d/dt > rdwt_movement_threshold_mps``;
    ``ρ = min(k·|r|, cap_ρ·dt)`` if ``|r|/dt ≥ rdwt_rotation_threshold_deg_per_s`` with
    ``k = rdwt_rotation_toward`` (0.20) turning toward the target, ``rdwt_rotation_away`` (0.49)
    away. The larger one is injected against the desired physical turn, ``φ = −s·max(ρ, κ)``; if it
    is 0 nothing happens (the smoothing memory is untouched). Otherwise φ is dampened by
    ``sin(90°·β/45°)`` when ``β ≤ 45°`` and by ``D/1.25`` when ``D ≤ 1.25 m`` (product), then
    smoothed ``φ = 0.875·φ_last + 0.125·φ`` with one memory per slot shared by rotation and
    curvature frames (OpenRDW ``SteerToRedirector.cs``). The target is the centre or, while the centre is at
    least 160° off, a temporary target ``rdwt_temp_target_distance_m`` to the centre's side,
    created once and then fixed in the physical frame.

    Parameters
    ----------
    mode, center, and the constants of :attr:`PARAMS` (defaults with citations); ``rdwt_*``
    parameters only matter in ``mode="rdwt"``, ``temp_target_distance_m``,
    ``rotation_gain_toward``, ``rotation_gain_away`` and ``curvature_deg_per_s`` only in
    ``mode="pasumi"``.

    Notes
    -----
    * **Centre.** ``center="room"`` (default) steers toward the room's centre, a point of the free
      space (:attr:`walker.world.Environment.center`). The authors hard-code (0, 0)
      (pasumi@c942b8e src/s2c.cpp), the bounding-box centre of every paper room (inside an
      obstacle in Exp 2 and 4); the paper's world files choose ``center: origin``.
    * **rdwt: from OpenRDW's injections to walker's gains (interpretation).** OpenRDW moves the
      user's own motion through both frames and injects φ into the virtual heading, so the
      physical heading turns ``−φ`` relative to the virtual one (docs/model.md#s2c). walker's path gives
      the virtual motion; the frame's virtual ``dθ`` and ``|Δp|`` stand in for the user's own
      per-frame motion in the thresholds, caps and proposals. Walking frames then get the exact
      equivalent, curvature ``−φ/dt`` rad/s. Turning frames get OpenRDW's effective ratio
      ``P/V = r/(r + φ)`` (1.25 toward and 0.671 away undampened),
      clamped to ``[1/(1 + rdwt_rotation_away), 1/(1 − rdwt_rotation_toward)]`` and set to the
      upper limit if ``r + φ`` does not have the sign of ``r`` (possible only when smoothing
      memory exceeds a tiny ``|dθ|``, e.g. on ORCA frames). With the default 4.5° turns the clamp
      never binds (the caps keep ``|φ| ≤ 1.5°``).
    * **rdwt: ties.** OpenRDW's ``sign(0) = +1`` means clockwise: a target exactly ahead or behind
      steers (and places the temporary target) to the right. The bearings ``β_c``, ``β`` are
      unsigned angles (a centre exactly behind is 180° off, unlike in ``pasumi`` mode).
    * **rdwt: frames with both dθ and a displacement** (ORCA paths) use the rotation branch only,
      as walker's gain contract requires (docs/model.md#gains); the injected φ still enters the memory.
    * Per-slot memory (rdwt smoothing and temporary target) is cleared by :meth:`start_trial` and
      is not touched during resets (the controller is not asked then).
    """

    name = "s2c"
    default_reset = "mr2c"
    PARAMS = param_table(
        Param(name="mode", default="pasumi", kind=str, choices=MODES,
              cite="docs/model.md#s2c; docs/differences.md#s2c-constants",
              doc="'pasumi': the Williams 2021 baseline; 'rdwt': the RDWT/OpenRDW textbook S2C"),
        Param(name="center", default="room", kind=str, choices=CENTERS,
              cite="docs/model.md#center (room; origin: the authors' (0, 0), pasumi@c942b8e "
                   "src/s2c.cpp; bbox)",
              doc="steering centre: the room's centre (physical.center, or the centre of the "
                  "largest circle in the free space), the origin, or the bounding-box centre"),
        Param(name="bearing_threshold_deg", default=160.0, kind=float, low=0.0, high=180.0,
              unit="deg", cite="docs/model.md#s2c (> in pasumi; >= in rdwt)",
              doc="centre this far off the heading → temporary target"),
        Param(name="dampening_bearing_deg", default=45.0, kind=float, low=0.0, low_open=True,
              high=180.0, unit="deg", cite="docs/model.md#s2c",
              doc="bearing below which the steering is dampened"),
        Param(name="dampening_distance_m", default=1.25, kind=float, low=0.0, low_open=True,
              unit="m", cite="docs/model.md#s2c",
              doc="target distance below which the steering is dampened"),
        Param(name="translation_gain_away", default=1.0, kind=float, low=MIN_TRANSLATION_GAIN,
              high=1.0, cite="docs/model.md#s2c-translation (Azmandian et al. 2015, "
                             "doi:10.2312/egve.20151315; 1: none, as the authors and OpenRDW)",
              doc="translation gain (physical/virtual) of walking frames heading away from "
                  "the target; 1 is none, walker.defaults.MIN_TRANSLATION_GAIN (0.86) the "
                  "perceptual limit"),
        # --- pasumi ---------------------------------------------------------------------------
        Param(name="temp_target_distance_m", default=5.0, kind=float, low=0.0, low_open=True,
              unit="m", cite="docs/model.md#s2c", doc="pasumi: temporary target distance (to the side)"),
        Param(name="rotation_gain_toward", default=1.35, kind=float, low=0.0, low_open=True,
              cite="docs/model.md#s2c; pasumi@c942b8e src/s2c.cpp",
              doc="pasumi: rotation gain turning toward the target"),
        Param(name="rotation_gain_away", default=0.81, kind=float, low=0.0, low_open=True,
              cite="docs/model.md#s2c; pasumi@c942b8e src/s2c.cpp", doc="pasumi: rotation gain turning away"),
        Param(name="curvature_deg_per_s", default=7.5, kind=float, low=0.0, unit="deg/s",
              cite="docs/model.md#s2c; pasumi@c942b8e src/s2c.cpp",
              doc="pasumi: undampened curvature rate (per time, applied on walking frames)"),
        # --- rdwt -----------------------------------------------------------------------------
        Param(name="rdwt_temp_target_distance_m", default=4.0, kind=float, low=0.0,
              low_open=True, unit="m", cite="docs/model.md#s2c; OpenRDW S2CRedirector.cs",
              doc="rdwt: temporary target distance (to the side)"),
        Param(name="rdwt_curvature_radius_m", default=7.5, kind=float, low=0.0, low_open=True,
              unit="m", cite="docs/model.md#s2c (R_c)", doc="rdwt: curvature proposal d/R per frame"),
        Param(name="rdwt_rotation_toward", default=0.20, kind=float, low=0.0, high=1.0,
              high_open=True, cite="docs/model.md#s2c (OpenRDW MIN_ROT_GAIN −0.20)",
              doc="rdwt: injection per unit turn when turning toward the target (P/V 1/(1−k))"),
        Param(name="rdwt_rotation_away", default=0.49, kind=float, low=0.0,
              cite="docs/model.md#s2c (OpenRDW MAX_ROT_GAIN +0.49)",
              doc="rdwt: injection per unit turn when turning away (P/V 1/(1+k))"),
        Param(name="rdwt_curvature_cap_deg_per_s", default=15.0, kind=float, low=0.0,
              unit="deg/s", cite="docs/model.md#s2c", doc="rdwt: cap of the curvature proposal"),
        Param(name="rdwt_rotation_cap_deg_per_s", default=30.0, kind=float, low=0.0,
              unit="deg/s", cite="docs/model.md#s2c", doc="rdwt: cap of the rotation proposal"),
        Param(name="rdwt_movement_threshold_mps", default=0.2, kind=float, low=0.0,
              unit="m/s", cite="docs/model.md#s2c", doc="rdwt: no curvature at or below this speed"),
        Param(name="rdwt_rotation_threshold_deg_per_s", default=1.5, kind=float, low=0.0,
              unit="deg/s", cite="docs/model.md#s2c", doc="rdwt: no rotation gain below this rate"),
        Param(name="rdwt_smoothing_factor", default=0.125, kind=float, low=0.0, high=1.0,
              cite="docs/model.md#s2c", doc="rdwt: weight of the new injection in the low-pass"),
        Param(name="rdwt_tie_deg", default=0.0, kind=float, low=0.0, high=10.0, unit="deg",
              cite="docs/model.md#s2c (OpenRDW S2CRedirector.cs: sign(0) = +1)",
              doc="rdwt: a centre within this of exactly behind is a tie, whose temporary "
                  "target goes to rdwt_tie_side (0: only an exact tie)"),
        Param(name="rdwt_tie_side", default="right", kind=str, choices=("right", "left"),
              cite="docs/model.md#s2c (right: OpenRDW's sign(0) = +1, a clockwise turn)",
              doc="rdwt: the side of a tie's temporary target"),
    )

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._rdwt = self._steers_as_rdwt()
        self._prm: PasumiParams | RdwtParams | None = None
        self.phi_last_rad = np.zeros(0)
        self.temp_target_on = np.zeros(0, dtype=np.bool_)
        self.temp_target_xy = np.zeros((0, 2))

    def _params(self, world: World) -> PasumiParams | RdwtParams:
        """The kernel's parameters for ``world`` (its centre, timestep and orbit)."""
        p = self.params
        rad = math.radians
        cx, cy = (float(c) for c in world.physical.named_center(str(p["center"])))
        if not self._rdwt:
            return PasumiParams(
                cx, cy, rad(p["bearing_threshold_deg"]), float(p["temp_target_distance_m"]),
                float(p["rotation_gain_toward"]), float(p["rotation_gain_away"]),
                rad(p["curvature_deg_per_s"]), rad(p["dampening_bearing_deg"]),
                float(p["dampening_distance_m"]), float(p["translation_gain_away"]))
        orbit, inside = self._orbit(world)
        return RdwtParams(
            cx, cy, rad(p["bearing_threshold_deg"]), float(p["rdwt_temp_target_distance_m"]),
            float(p["rdwt_curvature_radius_m"]), float(p["rdwt_rotation_toward"]),
            float(p["rdwt_rotation_away"]), rad(p["rdwt_curvature_cap_deg_per_s"]),
            rad(p["rdwt_rotation_cap_deg_per_s"]), float(p["rdwt_movement_threshold_mps"]),
            rad(p["rdwt_rotation_threshold_deg_per_s"]), float(p["rdwt_smoothing_factor"]),
            rad(p["dampening_bearing_deg"]), float(p["dampening_distance_m"]),
            float(world.user.timestep_s), float(orbit), float(inside),
            float(p["translation_gain_away"]), rad(p["rdwt_tie_deg"]),
            p["rdwt_tie_side"] == "left")

    def _steers_as_rdwt(self) -> bool:
        """Does this controller use RDWT/OpenRDW's steer-to rule (else the authors')?"""
        return self.params["mode"] == "rdwt"

    def _orbit(self, world: World) -> tuple[float, float]:
        """(orbit radius, angle inside the orbit); a radius of 0 means steer to the centre."""
        return 0.0, 0.0

    def bind(self, world: World, n_slots: int) -> None:
        """Fix the centre and the timestep for ``world``; allocate the per-slot rdwt memory."""
        super().bind(world, n_slots)
        self._prm = self._params(world)
        self._call = KernelCall()
        self.phi_last_rad = np.zeros(n_slots)
        self.temp_target_on = np.zeros(n_slots, dtype=np.bool_)
        self.temp_target_xy = np.zeros((n_slots, 2))

    def start_trial(self, slot: int) -> None:
        """Forget ``slot``'s smoothing memory and temporary target (rdwt)."""
        self.phi_last_rad[slot] = 0.0
        self.temp_target_on[slot] = False
        self.temp_target_xy[slot] = 0.0

    def decide(self, obs: Observation) -> Gains:
        """Gains for the slots with ``obs.decide`` (others keep their previous values)."""
        if obs.n_slots != self.phi_last_rad.shape[0]:
            raise ValueError(
                f"controller {self.name!r} is bound to {self.phi_last_rad.shape[0]} slots, "
                f"observation has {obs.n_slots}; call bind(world, n_slots) first"
            )
        self._call(obs, self._kernel_call)
        return self.gains

    def _kernel_call(self, obs: Observation) -> tuple:
        s = self.compiled_state(obs)
        if isinstance(s, S2CRdwtState):
            return s2c_rdwt_kernel, s.obs, s.prm, s.memory, s.gains
        return s2c_pasumi_kernel, s.obs, s.prm, s.gains

    def compiled_state(self, obs: Observation) -> S2CRdwtState | S2CPasumiState:
        """The kernel's arguments over ``obs`` (see :func:`walker.observation.compiled_decide`)."""
        o, g = ObservedArrays.of(obs), GainArrays.of(self.gains)
        if self._rdwt:
            memory = RdwtMemory(self.phi_last_rad, self.temp_target_on, self.temp_target_xy)
            return S2CRdwtState(o, self._prm, memory, g)
        return S2CPasumiState(o, self._prm, g)
