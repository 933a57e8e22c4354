"""Thomas & Rosenberg (2019) artificial potential field steering, as the paper's authors ran it.

The authors' ``apf_grad`` (pasumi@c942b8e src/apf_grad.cpp; docs/model.md#apf): each normal-mode
frame, the descent direction ĝ of the physical potential U = Σ 1/d
(:mod:`walker.geometry.potential`, sampled mode by default) is computed at the pre-update physical
position, with φ = signed_angle(heading → ĝ) (antiparallel → 0).

* Turning frame (dθ ≠ 0), rotation only: gain 1.24 when the turn goes toward ĝ's side
  (φ = 0 counts as left), else 0.67.
* Walking frame (dθ = 0, displacement ≠ 0): curvature at full strength, 7.6394 °/s = 360/(2π·7.5)
  per second of walking, toward ĝ's side (right iff φ < 0); translation 0.86 when the user walks
  against ĝ (heading·ĝ < 0), else 1.
* Neither: no redirection.

``gains="openrdw"`` uses OpenRDW's ThomasAPF rule instead (OpenRDW ``ThomasAPF_Redirector.cs``),
converted to physical/virtual ratios: rotation 1/(1 − 0.2) = 1.25 toward ĝ, 1/1.49 = 0.671 away
(injections capped at 30 °/s); curvature |Δp_phys|/7.5 m per frame (capped at 15 °/s); translation
1/1.14 when heading·ĝ < 0, on every frame with displacement; the larger of the rotation and
curvature injections is applied; ties of the side test count as "right" (Unity's sign(0) = +1).
Combine it with ``gradient="analytic"`` for OpenRDW's direction.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from numba import njit, types
from numba.extending import overload

from walker.controllers.base import BaseController, param_table
from walker.controllers.common import GainArrays, KernelCall, ObservedArrays, start_slot
from walker.defaults import (
    CURVATURE_RADIUS_M,
    MAX_ROTATION_GAIN,
    MIN_ROTATION_GAIN,
    MIN_TRANSLATION_GAIN,
)
from walker.geometry import signed_angle
from walker.geometry.potential import GRADIENT_MODES, MOVING_MODES, Field, FieldLayout, descent_at
from walker.observation import Gains, Observation, compiled_decide
from walker.params import Param
from walker.resets.gradient import PotentialField
from walker.world import World

__all__ = ["APF"]

# OpenRDW ThomasAPF constants (ThomasAPF_Redirector.cs; increments of the virtual heading per turn)
OPENRDW_ROTATION_TOWARD_INCREMENT = 0.20
"""Injected fraction of the user's turn when turning toward ĝ (→ P/V 1/(1 − 0.2) = 1.25)."""
OPENRDW_ROTATION_AWAY_INCREMENT = 0.49
"""Injected fraction when turning away from ĝ (→ P/V 1/1.49 = 0.671)."""
OPENRDW_ROTATION_CAP_RAD_PER_S = math.radians(30.0)
OPENRDW_CURVATURE_RADIUS_M = 7.5
OPENRDW_CURVATURE_CAP_RAD_PER_S = math.radians(15.0)
OPENRDW_TRANSLATION_INCREMENT = 0.14
"""Virtual step = 1.14 × physical step when walking against ĝ (→ P/V 1/1.14 = 0.877)."""


@njit(cache=True)
def _openrdw_rotation(dth, toward, cap):
    """P/V rotation gain of an OpenRDW injection for a virtual turn dth (rad, this frame).

    The user turns P physically and the virtual heading turns V = P ∓ k·P (k = 0.2 toward,
    0.49 away), with |k·P| capped at ``cap``. Returns (gain, |injection|).
    """
    v = abs(dth)
    if toward:
        p = v / (1.0 - OPENRDW_ROTATION_TOWARD_INCREMENT)
        if p - v > cap:
            p = v + cap
    else:
        p = v / (1.0 + OPENRDW_ROTATION_AWAY_INCREMENT)
        if v - p > cap:
            p = v - cap
    return p / v, abs(p - v)


class APFParams(NamedTuple):
    """APF's parameters as its kernel takes them (from :attr:`APF.PARAMS`)."""

    openrdw: bool
    """``gains="openrdw"``: OpenRDW's ThomasAPF rule (else the authors' ``apf_grad``)."""
    rotation_toward: float
    rotation_away: float
    curvature_rad_per_s: float
    translation_against: float
    dt: float
    """The world's timestep (s)."""


class APFArrays(NamedTuple):
    """:func:`_apf_kernel`'s arrays: the observation, the physical potential and the gains."""

    obs: ObservedArrays
    field: PotentialField
    gains: GainArrays


@njit(cache=True)
def _apf_kernel(a, prm):
    decide, _, phys, _, delta = a.obs
    (segs, n_segs, ring_xy, ring_off, n_rings, obj_start, obj_kind, first_moving, centres,
     moving_mode, gradient_mode, cand, cand_step, iscr, fscr) = a.field
    g_rot, g_trans, g_curv = a.gains
    dt = prm.dt
    for b in range(decide.shape[0]):
        redirect, dth, dpos = start_slot(decide, delta, g_rot, g_trans, g_curv, b)
        if not redirect:
            continue
        px = phys[b, 0]
        py = phys[b, 1]
        hx = math.cos(phys[b, 2])
        hy = math.sin(phys[b, 2])
        gx, gy, _ = descent_at(px, py, Field(segs[b], obj_start, obj_kind, first_moving,
                                             centres[b], moving_mode),
                               ring_xy[b], ring_off, n_rings, gradient_mode, cand, cand_step,
                               iscr, fscr)
        phi = signed_angle(hx, hy, gx, gy)
        against = hx * gx + hy * gy < 0.0
        if not prm.openrdw:
            right = phi < 0.0  # φ = 0 (ahead, behind, or no direction) counts as left
            if dth != 0.0:
                toward = (dth > 0.0) != right
                g_rot[b] = prm.rotation_toward if toward else prm.rotation_away
            elif dpos != 0.0:
                g_curv[b] = -prm.curvature_rad_per_s if right else prm.curvature_rad_per_s
                if against:
                    g_trans[b] = prm.translation_against
        else:
            right = phi <= 0.0  # Unity's sign(0) = +1: a tie counts as "clockwise" (right)
            gt = 1.0 / (1.0 + OPENRDW_TRANSLATION_INCREMENT) if against else 1.0
            kappa = 0.0
            if dpos != 0.0:
                g_trans[b] = gt
                kappa = min(gt * dpos / OPENRDW_CURVATURE_RADIUS_M,
                            OPENRDW_CURVATURE_CAP_RAD_PER_S * dt)
            rho = 0.0
            gain = 1.0
            if dth != 0.0:
                toward = (dth > 0.0) != right
                gain, rho = _openrdw_rotation(dth, toward, OPENRDW_ROTATION_CAP_RAD_PER_S * dt)
            if rho > kappa:
                g_rot[b] = gain
            elif kappa > 0.0:
                g_curv[b] = (-kappa if right else kappa) / dt


class APFState(NamedTuple):
    """:func:`_apf_kernel`'s arguments, for :func:`walker.observation.compiled_decide`."""

    arrays: APFArrays
    prm: APFParams


@overload(compiled_decide)
def _compiled_decide(state):
    if isinstance(state, types.BaseNamedTuple) and state.instance_class is APFState:
        def impl(state):
            _apf_kernel(state.arrays, state.prm)
        return impl
    return None


class APF(BaseController):
    """Artificial potential field steering (Thomas et al. 2019, the authors' ``apf_grad``).

    Resets with MR2C by default (paper §"Evaluation"; docs/model.md#resets). See the module
    docstring for the rule.
    """

    name = "apf"
    default_reset = "mr2c"
    PARAMS = param_table(
        Param(name="gradient", default="sampled", kind=str, choices=tuple(GRADIENT_MODES),
              cite="docs/model.md#potential (120 legal samples at 0.1 m)",
              doc="descent direction: sampled (authors), analytic (exact −∇U, OpenRDW), "
                  "openrdw2 (Σ unit/d with the inner-side edge filter)"),
        Param(name="moving", default="centre", kind=str, choices=tuple(MOVING_MODES),
              cite="docs/model.md#potential (the authors: a dynamic obstacle is its centre)",
              doc="how a physical moving obstacle enters U: its centre (authors) or its polygon"),
        Param(name="gains", default="pasumi", kind=str, choices=("pasumi", "openrdw"),
              cite="docs/model.md#apf; docs/differences.md#openrdw",
              doc="gain rule: the authors' apf_grad, or OpenRDW's ThomasAPF"),
        Param(name="rotation_toward", default=MAX_ROTATION_GAIN, kind=float, low=0.0, low_open=True,
              cite="docs/model.md#apf; docs/model.md#thresholds", doc="P/V rotation when turning "
              "toward ĝ's side (pasumi gains)"),
        Param(name="rotation_away", default=MIN_ROTATION_GAIN, kind=float, low=0.0, low_open=True,
              cite="docs/model.md#apf; docs/model.md#thresholds", doc="P/V rotation when turning away"),
        Param(name="curvature_deg_per_s", default=360.0 / (2.0 * math.pi * CURVATURE_RADIUS_M), kind=float,
              low=0.0, unit="deg/s", cite="docs/model.md#apf (360/(2π·7.5 m), per time)",
              doc="curvature rate on every walking frame, toward ĝ's side (pasumi gains)"),
        Param(name="translation_against", default=MIN_TRANSLATION_GAIN, kind=float, low=0.0, low_open=True,
              cite="docs/model.md#apf; docs/model.md#thresholds",
              doc="P/V translation when walking against ĝ (heading·ĝ < 0; pasumi gains)"),
    )

    def bind(self, world: World, n_slots: int) -> None:
        super().bind(world, n_slots)
        self._layout = FieldLayout.from_env(world.physical)
        self._scratch = self._layout.scratch()
        self._call = KernelCall()
        p = self.params
        self._prm = APFParams(p["gains"] == "openrdw", float(p["rotation_toward"]),
                              float(p["rotation_away"]),
                              math.radians(float(p["curvature_deg_per_s"])),
                              float(p["translation_against"]), float(world.user.timestep_s))

    def decide(self, obs: Observation) -> Gains:
        self._call(obs, self._kernel_call)
        return self.gains

    def _kernel_call(self, obs: Observation) -> tuple:
        s = self.compiled_state(obs)
        return _apf_kernel, s.arrays, s.prm

    def compiled_state(self, obs: Observation) -> APFState:
        """:func:`_apf_kernel`'s arguments over ``obs`` (see
        :func:`walker.observation.compiled_decide`)."""
        p = self.params
        field = PotentialField.of(obs.physical, self._layout, self._scratch, str(p["gradient"]),
                                  str(p["moving"]))
        return APFState(APFArrays(ObservedArrays.of(obs), field, GainArrays.of(self.gains)),
                        self._prm)
