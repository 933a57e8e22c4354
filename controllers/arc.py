"""Alignment-based redirection controller (ARC, Williams et al. 2021), as the authors coded it.

Every frame ARC compares the free distance ahead, to the right and to the left of the user in the
physical and the virtual environment and steers so that they agree (docs/model.md#arc). The per-frame work
for the whole batch is one compiled kernel, :func:`arc_kernel`.
"""

from __future__ import annotations

import math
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
from walker.geometry import MovingPolygons, scene_ray_cast
from walker.geometry.float32 import (
    curvature_deg_f32,
    rad_2_vec_f32,
    ray_distance_f32,
    slot_walls_f32,
    wall_buffers_f32,
)
from walker.geometry.visindex import EngineIndex, IndexArrays, engine_index, engine_ray_cast
from walker.observation import EnvView, Gains, Observation, compiled_decide
from walker.params import Param
from walker.world import World

__all__ = ["ARC", "ARCParams", "ARCArrays", "RayScene", "WallsF32", "arc_kernel", "arc_kernel_f32"]

INITIAL_PREV_LOSS_M = -1.0
"""``L_prev`` before a trial's first controller call (docs/model.md#arc, step 5)."""

IDENTITY_ROTATION_GAIN = 1.0
"""``g_prev`` of the rotation smoothing at the start of a trial (docs/model.md#arc, step 3)."""

SMOOTHING_MODES = ("authors", "working")
MEMORY_MODES = ("trial", "run")


class ARCParams(NamedTuple):
    """ARC's parameters as its kernels take them (from :attr:`ARC.PARAMS`)."""

    threshold_m: float
    min_rotation_gain: float
    max_rotation_gain: float
    min_translation_gain: float
    max_translation_gain: float
    curvature_rad_per_s: float
    """Full-strength curvature, 1/curvature_radius_m."""
    curvature_deg_f32: float
    """The same in the authors' float32 deg/s, 360 / (2π·r) (:func:`arc_kernel_f32`)."""
    full_curvature_loss_m: float
    smoothing_factor: float
    working: bool
    """``smoothing="working"``: turning frames update the smoothing memory."""

    @classmethod
    def of(cls, p) -> ARCParams:
        """From resolved :attr:`ARC.PARAMS` values."""
        r = float(p["curvature_radius_m"])
        return cls(float(p["threshold_m"]), float(p["min_rotation_gain"]),
                   float(p["max_rotation_gain"]), float(p["min_translation_gain"]),
                   float(p["max_translation_gain"]), 1.0 / r, float(curvature_deg_f32(r)),
                   float(p["full_curvature_loss_m"]), float(p["smoothing_factor"]),
                   p["smoothing"] == "working")


class RayScene(NamedTuple):
    """One environment's edges for :func:`arc_kernel`'s rays: ``segs`` (B, M, 4) with the first
    ``n`` used, ``ring_xy`` (B, R, 2) and where the moving polygons are in them (``moving``: the
    sweep's prune, :func:`walker.geometry.scene_ray_cast`), and its index
    (:func:`walker.geometry.visindex.engine_index`; queried only when the kernel's switch for it
    is True)."""

    segs: np.ndarray
    n: int
    ring_xy: np.ndarray
    moving: MovingPolygons
    ix: IndexArrays

    @classmethod
    def of(cls, view: EnvView, ix: IndexArrays) -> RayScene:
        env = view.env
        return cls(view.segs, view.n_segs, view.ring_xy,
                   MovingPolygons(env.ring_off, env.n_static_segs, env.n_static_rings,
                                  view.n_rings, np.ascontiguousarray(env.moving_radii,
                                                                     dtype=np.float64)), ix)


class WallsF32(NamedTuple):
    """One environment's edges for :func:`arc_kernel_f32`: ``segs`` (B, M, 4), ``n`` used, the
    first ``n_static`` static, and :func:`walker.geometry.float32.wall_buffers_f32`'s ``static``
    walls and ``buf`` scratch."""

    segs: np.ndarray
    n: int
    n_static: int
    static: np.ndarray
    buf: np.ndarray


class ARCArrays(NamedTuple):
    """:func:`arc_kernel`'s (``physical``, ``virtual``: :class:`RayScene`) or
    :func:`arc_kernel_f32`'s (:class:`WallsF32`) arrays."""

    obs: ObservedArrays
    physical: RayScene | WallsF32
    virtual: RayScene | WallsF32
    prev_loss: np.ndarray
    """(B,) ``L_prev``, updated in place."""
    prev_gain: np.ndarray
    """(B,) ``g_prev`` of the rotation smoothing, updated in place."""
    gains: GainArrays


@njit(cache=True, inline="always")
def _three_rays(pose, segs, n, ring_xy, moving, use, ix):
    """Free distance forward, right (h_y, −h_x) and left (−h_y, h_x) of ``pose`` (docs/model.md#arc);
    through the index ``ix`` if ``use`` (equal values)."""
    hx = math.cos(pose[2])
    hy = math.sin(pose[2])
    x = pose[0]
    y = pose[1]
    # `use is not None` is decided at compile time when use is None (inlined, the test is on
    # arc_kernel's own argument): small worlds then compile no index query
    if use is not None and use:
        return (engine_ray_cast(x, y, hx, hy, use, ix, segs, n),
                engine_ray_cast(x, y, hy, -hx, use, ix, segs, n),
                engine_ray_cast(x, y, -hy, hx, use, ix, segs, n))
    # the sweep: one test here, not one per ray (the index tuple stays unpassed)
    return (scene_ray_cast(x, y, hx, hy, segs, ring_xy, moving),
            scene_ray_cast(x, y, hy, -hx, segs, ring_xy, moving),
            scene_ray_cast(x, y, -hy, hx, segs, ring_xy, moving))


@njit(cache=True)
def arc_kernel(a, prm, puse, vuse):
    """ARC's gains for every slot with ``decide[b]`` (docs/model.md#arc); other slots are left untouched.

    ``a`` is an :class:`ARCArrays` of :class:`RayScene`: the observation's pre-update poses
    (docs/model.md#frame-loop) and virtual deltas, each environment's edges (moving obstacles at
    their current place), the per-slot memory and the output gains (rotation and translation
    physical/virtual, curvature in rad/s, + = left). ``prm``: :class:`ARCParams`. ``puse``,
    ``vuse``: each environment's index switch (:func:`walker.geometry.visindex.engine_index`):
    True casts the rays through the index, with the same distances; None (small worlds): the
    sweeps, and the index's kernels are not compiled.
    """
    decide, first_frame, phys, virt, delta = a.obs
    psegs, pn, pring, pmoving, pix = a.physical
    vsegs, vn, vring, vmoving, vix = a.virtual
    prev_loss = a.prev_loss
    prev_gain = a.prev_gain
    g_rot, g_trans, g_curv = a.gains
    threshold = prm.threshold_m
    alpha = prm.smoothing_factor
    working = prm.working
    for b in range(decide.shape[0]):
        if not decide[b]:
            continue
        # 1. rays from the pre-update poses
        p_n, p_e, p_w = _three_rays(phys[b], psegs[b], pn, pring[b], pmoving, puse, pix)
        v_n, v_e, v_w = _three_rays(virt[b], vsegs[b], vn, vring[b], vmoving, vuse, vix)
        l_n = p_n - v_n
        l_e = p_e - v_e
        l_w = p_w - v_w
        # 2. total loss
        loss = abs(l_n) + abs(l_e) + abs(l_w)
        rot = 1.0
        trans = 1.0
        curv = 0.0
        dth = delta[b, 2]
        # 3. below the threshold, or the trial's first frame: no redirection
        if loss >= threshold and not first_frame[b]:
            if dth != 0.0:
                # 4. turning frame: rotation only
                target = prm.min_rotation_gain if loss > prev_loss[b] else prm.max_rotation_gain
                rot = (1.0 - alpha) * prev_gain[b] + alpha * target
            elif delta[b, 0] != 0.0 or delta[b, 1] != 0.0:
                # 5. walking frame: curvature toward the more misaligned side, translation P_N/V_N
                full = prm.curvature_rad_per_s
                scale_m = prm.full_curvature_loss_m
                if l_w > l_e:
                    curv = full * min(1.0, abs(l_w) / scale_m)
                elif l_e > l_w:
                    curv = -full * min(1.0, abs(l_e) / scale_m)
                if l_n != 0.0:
                    hi = prm.max_translation_gain
                    trans = p_n / v_n if v_n > 0.0 else hi
                    trans = min(max(trans, prm.min_translation_gain), hi)
        if working and dth != 0.0:
            prev_gain[b] = rot
        # 6. remember the loss on every controller call
        prev_loss[b] = loss
        g_rot[b] = rot
        g_trans[b] = trans
        g_curv[b] = curv


class ARCState(NamedTuple):
    """:func:`arc_kernel`'s arguments, for :func:`walker.observation.compiled_decide`."""

    arrays: ARCArrays
    prm: ARCParams
    puse: bool | None
    vuse: bool | None


@overload(compiled_decide)
def _compiled_decide(state):
    if isinstance(state, types.BaseNamedTuple) and state.instance_class is ARCState:
        def impl(state):
            arc_kernel(state.arrays, state.prm, state.puse, state.vuse)
        return impl
    return None


@njit(cache=True)
def _three_rays_f32(pose, walls, n):
    """:func:`_three_rays` as the authors' ``arc::update_losses`` casts them, in float32."""
    hx, hy = rad_2_vec_f32(np.float32(pose[2]))
    x = np.float32(pose[0])
    y = np.float32(pose[1])
    return (ray_distance_f32(x, y, hx, hy, walls, n), ray_distance_f32(x, y, hy, -hx, walls, n),
            ray_distance_f32(x, y, -hy, hx, walls, n))


@njit(cache=True)
def arc_kernel_f32(a, prm):
    """:func:`arc_kernel` as the authors' ``arc::update`` computes it in float32
    (``src/arc.cpp`` at 94e7159; ``simulation.arithmetic: authors``, docs/model.md#arithmetic),
    on an :class:`ARCArrays` of :class:`WallsF32`.

    Rays, losses and their comparisons in float32; the rotation gain
    ``(1 − a)·g_prev + a·g_target``, the curvature ``radians(min(c·|min(1, L)|, c))`` in rad/s
    with ``c = prm.curvature_deg_f32`` their ``360 / (2π·r)`` in deg/s (``L`` divided by
    ``full_curvature_loss_m``, 1 by default) and the translation gain ``clamp(P_N / V_N)`` in
    float32. The outputs are float32 values.
    """
    f32 = np.float32
    decide, first_frame, phys, virt, delta = a.obs
    psegs, pn, pns, pstatic, pbuf = a.physical
    vsegs, vn, vns, vstatic, vbuf = a.virtual
    prev_loss = a.prev_loss
    prev_gain = a.prev_gain
    g_rot, g_trans, g_curv = a.gains
    threshold = f32(prm.threshold_m)
    alpha = f32(prm.smoothing_factor)
    full = f32(prm.curvature_deg_f32)
    scale_m = f32(prm.full_curvature_loss_m)
    lo = f32(prm.min_translation_gain)
    hi = f32(prm.max_translation_gain)
    working = prm.working
    for b in range(decide.shape[0]):
        if not decide[b]:
            continue
        mp = slot_walls_f32(pstatic, psegs[b], pns, pn, pbuf)
        mv = slot_walls_f32(vstatic, vsegs[b], vns, vn, vbuf)
        p_n, p_e, p_w = _three_rays_f32(phys[b], pbuf, mp)
        v_n, v_e, v_w = _three_rays_f32(virt[b], vbuf, mv)
        l_n = p_n - v_n
        l_e = p_e - v_e
        l_w = p_w - v_w
        loss = abs(l_n) + abs(l_e) + abs(l_w)
        rot = f32(1.0)
        trans = f32(1.0)
        curv = f32(0.0)
        dth = delta[b, 2]
        if not (loss < threshold or first_frame[b]):
            if dth != 0.0:
                target = f32(prm.min_rotation_gain if loss > f32(prev_loss[b])
                             else prm.max_rotation_gain)
                rot = (f32(1.0) - alpha) * f32(prev_gain[b]) + target * alpha
            elif delta[b, 0] != 0.0 or delta[b, 1] != 0.0:
                if l_w > l_e:  # set_curvature_gain in deg/s, then math::radians
                    c = min(full * abs(min(f32(1.0), l_w / scale_m)), full)
                    curv = (c * f32(math.pi)) / f32(180.0)
                elif l_e > l_w:
                    c = min(full * abs(min(f32(1.0), l_e / scale_m)), full)
                    curv = -((c * f32(math.pi)) / f32(180.0))
                if l_n != 0.0:
                    trans = p_n / v_n
                    if not trans > lo:
                        trans = lo
                    if not trans < hi:
                        trans = hi
        if working and dth != 0.0:
            prev_gain[b] = rot
        prev_loss[b] = loss
        g_rot[b] = rot
        g_trans[b] = trans
        g_curv[b] = curv


class ARC(BaseController):
    """Alignment-based redirection (docs/model.md#arc), with the authors' quirks by default.

    Each normal-mode frame, from the pre-update poses (docs/model.md#frame-loop):

    1. Ray distances (docs/model.md#geometry: centre-based, all edges including moving obstacles at
       their current place) forward, right and left of the user in both environments; losses
       ``L_N = P_N − V_N``, ``L_E = P_right − V_right``, ``L_W = P_left − V_left``.
    2. Total loss ``L = |L_N| + |L_E| + |L_W|``.
    3. ``L < threshold_m`` or the trial's first frame: no redirection (identity gains).
    4. Turning frame (``dθ ≠ 0``): rotation gain ``(1 − a)·g_prev + a·g_target``, with
       ``a = smoothing_factor`` and ``g_target = min_rotation_gain`` if ``L > L_prev`` (the
       alignment got worse since the last call) else ``max_rotation_gain``; translation 1 and no
       curvature, also when the frame has a displacement as well (ORCA paths, docs/model.md#gains).
    5. Walking frame: curvature of ``full·min(1, |L_side| / full_curvature_loss_m)`` toward the
       side with the larger of ``L_W`` (left, +) and ``L_E`` (right, −), none on a tie, where
       ``full = 1/curvature_radius_m`` rad/s (the authors' 360/(2π·7.5) = 7.6394 °/s, a per-time
       rate applied as rate·dt, docs/model.md#gains); translation ``clamp(P_N/V_N, min, max)`` if ``L_N ≠ 0``.
    6. ``L_prev := L`` on every call (below-threshold and first frames included); not during
       resets, when the controller is not asked.

    Parameters
    ----------
    threshold_m, min_rotation_gain, max_rotation_gain, min_translation_gain,
    max_translation_gain, curvature_radius_m, full_curvature_loss_m, smoothing_factor, smoothing
        See :attr:`PARAMS` (defaults and citations). ``min_*`` must not exceed ``max_*``.

    Notes
    -----
    * **Smoothing.** The authors never update ``g_prev`` (it stays 1), so the rotation gain is
      always 0.95875 or 1.03 (docs/differences.md#arc-smoothing); that is ``smoothing="authors"``, the
      default, needed to match their numbers. ``smoothing="working"`` does what the smoothing was
      evidently meant to do: after every turning frame ``g_prev`` becomes the rotation gain just
      returned (1 on below-threshold and first frames), so the gain approaches
      ``min_rotation_gain`` / ``max_rotation_gain`` geometrically within a turn; walking frames
      leave ``g_prev`` alone.
    * **Per-trial memory (deliberate difference).** The authors keep ``L_prev`` across paths and
      skip only global frame 0 (docs/differences.md#carry-over). In walker every trial is
      independent of the others and of its slot, so the first-frame exception applies at each
      trial's first frame (``obs.first_frame``) and ``L_prev`` starts at −1 (and ``g_prev`` at 1)
      in every trial (:meth:`start_trial`). ``memory="run"`` does what the authors do: path k
      starts from path k−1's ``L_prev`` and its first frame is redirected; the simulation then
      walks the paths of a run as one chain (docs/model.md#arc-memory), which gives the same
      results for any number of workers or slots and for resumed runs, at the cost of walking
      paths 0..k−1 in every process that needs path k.
    * A virtual forward distance of 0 (only possible on an edge) gives the maximum translation
      gain, the limit of ``P_N/V_N``.
    """

    name = "arc"
    default_reset = "r2fd"
    ORDERED = (("min_rotation_gain", "max_rotation_gain"),
               ("min_translation_gain", "max_translation_gain"))
    PARAMS = param_table(
        Param(name="threshold_m", default=0.1, kind=float, low=0.0, unit="m",
              cite="docs/model.md#arc; pasumi@8273d1e src/arc.cpp",
              doc="no redirection while the total loss is below this"),
        Param(name="min_rotation_gain", default=MIN_ROTATION_GAIN, kind=float, low=0.0, low_open=True,
              cite="docs/model.md#arc", doc="rotation target when the alignment got worse"),
        Param(name="max_rotation_gain", default=MAX_ROTATION_GAIN, kind=float, low=0.0, low_open=True,
              cite="docs/model.md#arc", doc="rotation target when the alignment did not worsen"),
        Param(name="min_translation_gain", default=MIN_TRANSLATION_GAIN, kind=float, low=0.0,
              low_open=True, cite="docs/model.md#arc; docs/model.md#thresholds",
              doc="lower clamp of P_N/V_N"),
        Param(name="max_translation_gain", default=MAX_TRANSLATION_GAIN, kind=float, low=0.0,
              low_open=True, cite="docs/model.md#arc; docs/model.md#thresholds",
              doc="upper clamp of P_N/V_N"),
        Param(name="curvature_radius_m", default=CURVATURE_RADIUS_M, kind=float, low=0.0, low_open=True,
              unit="m", cite="docs/model.md#thresholds (7.5 m → 7.6394 °/s)",
              doc="full-strength curvature is 1/radius rad/s (per time, as the authors apply it)"),
        Param(name="full_curvature_loss_m", default=1.0, kind=float, low=0.0, low_open=True,
              unit="m", cite="docs/model.md#arc (min(1, |L|))",
              doc="side loss at which the curvature reaches full strength"),
        Param(name="smoothing_factor", default=0.125, kind=float, low=0.0, high=1.0,
              cite="docs/model.md#arc; pasumi@8273d1e src/arc.cpp",
              doc="weight of the target gain in the rotation-gain low-pass"),
        Param(name="smoothing", default="authors", kind=str, choices=SMOOTHING_MODES,
              cite="docs/differences.md#arc-smoothing",
              doc="'authors': g_prev is never updated (gains 0.95875 / 1.03); 'working': g_prev "
                  "is the last turning frame's gain"),
        Param(name="memory", default="trial", kind=str, choices=MEMORY_MODES,
              cite="docs/model.md#arc-memory (run: github.com/pasumi/pasumi src/arc.cpp at "
                   "94e7159, prev_loss is never reset and only timestep 0 is skipped)",
              doc="'trial': L_prev and the first-frame exception start afresh in every trial "
                  "(trials independent); 'run': as the authors, L_prev passes from each path to "
                  "the next and only path 0's first frame is skipped, so the paths of a run are "
                  "walked as one chain in path order"),
    )

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._prm = ARCParams.of(self.params)
        self._run_memory = self.params["memory"] == "run"
        self.prev_loss_m = np.zeros(0)
        self.prev_rotation_gain = np.zeros(0)
        self._fresh = np.zeros(0, dtype=np.bool_)
        self._first = np.zeros(0, dtype=np.bool_)
        self._call = KernelCall()
        self._index: tuple[EngineIndex, EngineIndex] | None = None
        # simulation.arithmetic authors: each environment's wall_buffers_f32, else None
        self._f32: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None

    def bind(self, world: World, n_slots: int) -> None:
        """Allocate the per-slot memory (``L_prev``, ``g_prev``) for ``n_slots`` slots."""
        super().bind(world, n_slots)
        self.prev_loss_m = np.full(n_slots, INITIAL_PREV_LOSS_M)
        self.prev_rotation_gain = np.full(n_slots, IDENTITY_ROTATION_GAIN)
        self._fresh = np.ones(n_slots, dtype=np.bool_)
        self._first = np.zeros(n_slots, dtype=np.bool_)  # memory="run": first_frame & _fresh
        self._call = KernelCall()
        self._index = (engine_index(world.physical), engine_index(world.virtual))
        self._f32 = None
        if world.rules.authors_arithmetic:  # docs/model.md#arithmetic
            self._f32 = (wall_buffers_f32(world.physical), wall_buffers_f32(world.virtual))

    def start_trial(self, slot: int) -> None:
        """Forget ``slot``'s memory: ``L_prev = −1``, ``g_prev = 1`` (see Notes)."""
        self.prev_loss_m[slot] = INITIAL_PREV_LOSS_M
        self.prev_rotation_gain[slot] = IDENTITY_ROTATION_GAIN
        self._fresh[slot] = True

    @property
    def carries_memory(self) -> bool:
        """``memory="run"``: the authors' L_prev passes from each path to the next."""
        return self._run_memory

    def memory(self, slot: int):
        """``(L_prev, g_prev)`` at the end of ``slot``'s trial."""
        return (float(self.prev_loss_m[slot]), float(self.prev_rotation_gain[slot]))

    def restore_memory(self, slot: int, memory) -> None:
        """Continue from the previous path's ``(L_prev, g_prev)``; this trial's first frame is
        then redirected like any other (the authors skip only the run's first frame)."""
        self.prev_loss_m[slot], self.prev_rotation_gain[slot] = memory
        self._fresh[slot] = False

    def decide(self, obs: Observation) -> Gains:
        """Gains for the slots with ``obs.decide`` (others keep their previous values)."""
        self._check_bound(obs)
        if self._run_memory:
            np.logical_and(obs.first_frame, self._fresh, out=self._first)
        self._call(obs, self._kernel_call)
        return self.gains

    def _kernel_call(self, obs: Observation) -> tuple:
        first = self._first if self._run_memory else obs.first_frame
        if self._f32 is not None:
            (pstatic, pbuf), (vstatic, vbuf) = self._f32
            p, v = obs.physical, obs.virtual
            arrays = self._arrays(obs, first,
                                  WallsF32(p.segs, p.n_segs, p.n_static_segs, pstatic, pbuf),
                                  WallsF32(v.segs, v.n_segs, v.n_static_segs, vstatic, vbuf))
            return arc_kernel_f32, arrays, self._prm
        s = self._state(obs, first)
        return arc_kernel, s.arrays, s.prm, s.puse, s.vuse

    def compiled_state(self, obs: Observation) -> ARCState | None:
        """:func:`arc_kernel`'s arguments over ``obs`` (see
        :func:`walker.observation.compiled_decide`); ``None`` in the authors' float32
        arithmetic and with the run-long memory (their first-frame mask is Python's, per frame)."""
        self._check_bound(obs)
        if self._f32 is not None or self._run_memory:
            return None
        return self._state(obs, obs.first_frame)

    def _check_bound(self, obs: Observation) -> None:
        if obs.n_slots != self.prev_loss_m.shape[0]:
            raise ValueError(
                f"controller {self.name!r} is bound to {self.prev_loss_m.shape[0]} slots, "
                f"observation has {obs.n_slots}; call bind(world, n_slots) first"
            )

    def _arrays(self, obs: Observation, first: np.ndarray, physical, virtual) -> ARCArrays:
        return ARCArrays(ObservedArrays.of(obs, first), physical, virtual, self.prev_loss_m,
                         self.prev_rotation_gain, GainArrays.of(self.gains))

    def _state(self, obs: Observation, first: np.ndarray) -> ARCState:
        p, v = obs.physical, obs.virtual
        pi, vi = self._index
        arrays = self._arrays(obs, first, RayScene.of(p, pi.arrays), RayScene.of(v, vi.arrays))
        return ARCState(arrays, self._prm, pi.use, vi.use)
