"""The frame loop's state structs (docs/model.md#frame-loop).

Every kernel of :mod:`walker.simulation.frame` and the loop of :mod:`walker.simulation.loop` take
these instead of their arrays one by one: :class:`SlotArrays`, the batch's per-slot state (the
attributes of :class:`walker.simulation.sim.BatchSimulation` of the same names, the same arrays);
:class:`EnvArrays`, one environment's geometry and moving obstacles (its layout
:class:`EnvGeometry`, kept apart so that the queries of one slot take only it); :class:`FrameConstants`, the
rules and the user; :class:`ResetConstants`, how a reset is executed. They are plain
``NamedTuple`` s so that numba passes them as structs (a field access costs nothing).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from walker.geometry.visindex import IndexArrays

__all__ = ["SlotArrays", "ResetArrays", "EnvGeometry", "EnvArrays", "FrameConstants", "ResetConstants"]


class SlotArrays(NamedTuple):
    """The per-slot state of a batch (B slots); ``walker.simulation.frame`` says what each holds."""

    live: np.ndarray
    """(B,) bool: the slot walks a trial."""
    mode: np.ndarray
    """(B,) int64: ``MODE_OK`` or ``MODE_RESET``."""
    reset_timer: np.ndarray
    post_dyn: np.ndarray
    """(B,) int64: frames left in which the trigger stays disarmed after a reset at a moving object."""
    cursor: np.ndarray
    """(B,) int64: the next path entry."""
    n_entries: np.ndarray
    entries: np.ndarray
    """(B, N, 3): each slot's virtual path (a new, longer trial regrows it)."""
    queue: np.ndarray
    """(B, n_turn + 1, 3): the reset's virtual entries, played before the path's."""
    q_pos: np.ndarray
    q_len: np.ndarray
    prev: np.ndarray
    """(B, 3): the last consumed entry."""
    entry: np.ndarray
    """(B, 3): this frame's entry."""
    delta: np.ndarray
    """(B, 3): the virtual motion of this frame, ``entry - prev`` (the turn as a signed angle)."""
    decide: np.ndarray
    """(B,) bool: the controller decides this slot's gains this frame (normal mode)."""
    from_path: np.ndarray
    first: np.ndarray
    """(B,) bool: the trial's first frame."""
    reset_gain: np.ndarray
    reset_turn: np.ndarray
    phys: np.ndarray
    virt: np.ndarray
    old_phys: np.ndarray
    old_virt: np.ndarray
    tracked: np.ndarray
    """(B, 3): the physical pose a tracking driver reports for this frame (docs/drivers.md)."""
    turn_left: np.ndarray
    """(B,) float64: with a tracking driver, the physical turn left of the reset (signed)."""
    flag: np.ndarray
    """(B,) bool: a reset waits to start."""
    start: np.ndarray
    done: np.ndarray
    frames: np.ndarray
    reset_frames: np.ndarray
    resets: np.ndarray
    undone: np.ndarray
    vdist: np.ndarray
    pdist: np.ndarray
    stall: np.ndarray
    colliding: np.ndarray
    collisions: np.ndarray
    collision_frames: np.ndarray
    clear_now: np.ndarray
    acc: np.ndarray
    """(B, METRIC_SLOTS): the metric accumulator (``walker.simulation.frame.record_metrics``)."""
    vcontacts: np.ndarray
    others: np.ndarray
    """(B, users - 1) int64: slot b's j-th other user's slot."""
    others_pose: np.ndarray
    others_present: np.ndarray
    g_rot: np.ndarray
    g_trans: np.ndarray
    g_curv: np.ndarray
    """(B,) float64 each: this frame's gains (the controller's buffers, or the driver's)."""
    code: np.ndarray
    """(B, N_CONTACTS) int64: what pymunk would answer (yes, no, ask) at the state classified."""
    contact: np.ndarray
    """(B, N_CONTACTS) bool: the frame's contacts (``walker.simulation.frame.CONTACT_NAMES``)."""
    pymunk: np.ndarray
    """(B, N_CONTACTS) bool: pymunk's answers, written by the caller after ``NEED_PHYSICS``."""
    dist: np.ndarray
    """(B, 4) float64: the centre's signed distances (``walker.simulation.frame.D_*`` columns)."""
    bad: np.ndarray
    """(B,) bool: the slot's step was undone this frame."""
    affected: np.ndarray
    """(B,) bool: a slot of a trial with an undone step this frame (its end state is asked)."""
    need: np.ndarray
    """(2,) bool, set with ``NEED_PHYSICS``: step the physical / the virtual space."""
    phase: np.ndarray
    """(1,) int64: where a paused frame resumes (``walker.simulation.loop.PHASE_*``)."""


class ResetArrays(NamedTuple):
    """What a reset's start reads and writes (:func:`walker.simulation.frame.start_resets`): the
    same arrays as :class:`SlotArrays`' and the environments' fields of these names (``pm_*`` the
    physical moving obstacles', ``vm_pause`` the virtual ones'). Called from Python once per
    frame with resets, it is kept narrow: numba types every array of its arguments per call."""

    phys: np.ndarray
    virt: np.ndarray
    prev: np.ndarray
    queue: np.ndarray
    q_pos: np.ndarray
    q_len: np.ndarray
    mode: np.ndarray
    reset_timer: np.ndarray
    reset_gain: np.ndarray
    reset_turn: np.ndarray
    turn_left: np.ndarray
    resets: np.ndarray
    reset_frames: np.ndarray
    stall: np.ndarray
    post_dyn: np.ndarray
    pm_pause: np.ndarray
    pm_cool: np.ndarray
    vm_pause: np.ndarray


class EnvGeometry(NamedTuple):
    """An environment's layout: which edges and rings are whose (the same for every slot)."""

    ring_off: np.ndarray
    seg_obj: np.ndarray
    obj_kind: np.ndarray
    n_segs: int
    n_rings: int
    n_static_segs: int
    n_static_rings: int
    ring_static: int
    """Ring vertices of the static geometry (where the moving polygons' vertices start)."""


class EnvArrays(NamedTuple):
    """One environment for all slots: its geometry and its moving obstacles' state."""

    k: int
    """Moving obstacles (other users' bodies included, last)."""
    sync: np.ndarray
    loop: np.ndarray
    tracks: np.ndarray
    """(B, K, T, 2): each slot's moving-obstacle tracks (a longer trial regrows them)."""
    track_len: np.ndarray
    idx: np.ndarray
    pause: np.ndarray
    still: np.ndarray
    cool: np.ndarray
    centres: np.ndarray
    old_centres: np.ndarray
    released: np.ndarray
    """(B,) pauses cut short by the bound (docs/model.md#moving-pause), counted per trial."""
    radii: np.ndarray
    sides: np.ndarray
    segs: np.ndarray
    """(B, M, 4): each slot's edges, the static ones first, then the moving polygons'."""
    ring_xy: np.ndarray
    geo: EnvGeometry
    use_index: bool | None
    """True: the static clearance through the visibility index (a big world:
    docs/visindex.md#engine); None: the sweeps (the index's kernels are then not compiled)."""
    ix: IndexArrays
    """The environment's index (a placeholder unless ``use_index``)."""
    h: np.ndarray
    """(16,) float64 scratch of the index's exact point location."""


class FrameConstants(NamedTuple):
    """The rules and the user of a simulation."""

    dt: float
    authors: bool | None
    """True: ``simulation.arithmetic: authors`` (docs/model.md#arithmetic); None: float64 (the
    float32 branches are then not compiled, :func:`walker.simulation.frame.prepare_frame`)."""
    authors_double_cos: bool
    tracked: bool | None
    """True: the physical pose comes from a tracking driver (docs/drivers.md); None: from the
    path follower (the tracking branches are then not compiled)."""
    max_still: int
    walk_after: int
    body: bool
    corner_normal: bool
    radius_m: float
    trigger_m: float
    margin_m: float
    """Where a signed distance is within this of a radius, pymunk decides the contact."""
    cx: float
    cy: float
    park_x: float
    park_y: float
    first_body: int
    users: int
    solid_segs: int
    solid_rings: int


class ResetConstants(NamedTuple):
    """How a reset is executed (:func:`walker.simulation.frame.start_resets`)."""

    n_turn: int
    """Frames of the virtual 360° turn."""
    turn_step: float
    """The virtual turn per frame (rad)."""
    antiparallel_fix: bool
    freeze: bool
    exact: bool
    post_dyn_frames: int
    pause_v_extra: int
    pause_p_extra: int
    authors: bool | None
    """True: the turn in the authors' float32, with ``authors_turn_step``."""
    authors_turn_step: float
