"""Compiled kernels of one frame for a batch of trial slots (docs/model.md#frame-loop).

The loop (:func:`walker.simulation.loop.run_frames`) calls them in this order every frame::

    prepare_frame     timers, next entry (reset queue first, then the path), virtual deltas
                      (a tracking driver: the tracked pose's motion instead)
    advance_moving    moving obstacles: one step, or in step with the user's path entries
    decide            gains for the slots in normal mode (pre-update poses): the controller's
                      compiled decision, or the driver's from outside
    apply_motion      new physical / virtual poses from the gains (docs/model.md#gains)
    place_users       the other users' bodies where those users are now
    measure, classify the contacts the centre's signed distances decide; pymunk the others
    resolve           the frame's contacts
    undo_frame        undo (docs/model.md#contact) or consume the entry
    (again)           a trial with an undone step: its contacts where its users end the frame
    end_frame         contacts counted, the reset trigger (docs/model.md#facing)
    record_metrics    the per-trial metrics
    policy            reset directions for the slots whose reset starts this frame (Python)
    start_resets      the virtual 360° turn with the long-way physical turn (docs/model.md#reset-execution)

Kernels take the state structs of :mod:`walker.simulation.state`: ``s`` the batch's
:class:`~walker.simulation.state.SlotArrays`, ``pm`` / ``vm`` / ``e`` an environment's
:class:`~walker.simulation.state.EnvArrays`, ``c`` the
:class:`~walker.simulation.state.FrameConstants`. A kernel touches only slots with ``live[b]``
(or a mask it is given).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from walker.geometry import (
    PRUNE_MARGIN_M,
    clearance_range,
    facing_normal,
    is_legal,
    nearest_object,
    placed_polygon_centre,
    point_in_ring,
    point_segment_distance,
    segments_intersect,
    signed_angle,
    wrap_angle,
)
from walker.geometry.float32 import (
    TWO_PI_F32,
    clamp_rotation_f32,
    fmod_f32,
    rad_2_vec_f32,
    signed_angle_f32,
    virtual_turn_f32,
)
from walker.geometry.visindex import index_clearance, index_free
from walker.world import ObjectKind, place_polygon, unit_polygon

__all__ = [
    "MODE_OK",
    "MODE_RESET",
    "SYNC_FRAME",
    "SYNC_PATH",
    "SYNC_USER",
    "prepare_frame",
    "place_users",
    "advance_moving",
    "place_moving",
    "apply_motion",
    "start_resets",
    "record_metrics",
    "trigger_armed",
    "trigger_fires",
    "nearest_solid",
    "signed_clearances",
    "measure",
    "classify",
    "resolve",
    "undo_frame",
    "affected_groups",
    "end_frame",
    "hold_path_synced",
    "CONTACT_NAMES",
    "N_CONTACTS",
    "METRIC_SLOTS",
    "TRACE_COLUMNS",
]

MODE_OK = 0
MODE_RESET = 1
SYNC_FRAME = 0  # obstacle advances one track point per frame, pauses at resets (docs/model.md#moving-pause)
_MOVING = ObjectKind.MOVING  # numba sees module ints as constants
SYNC_PATH = 1  # obstacle is where the track says after the user's consumed entries (docs/model.md#orca)
SYNC_USER = 2  # another user's body: the simulation puts it where that user is (place_users)
TURN_DONE_RAD = 1e-9
"""A tracked reset's turn is done within this of its end: the turn made is summed from the
tracked headings' differences, whose rounding would otherwise leave a turn made in full a hair
short."""

TRACE_COLUMNS = (
    "frame", "t_s", "phys_x", "phys_y", "phys_heading_rad", "virt_x", "virt_y",
    "virt_heading_rad", "mode", "g_r", "g_t", "curvature_rad_per_s", "reset_started",
    "contact_body_static", "contact_body_moving", "contact_buffer", "contact_virtual_body",
    "contact_virtual_buffer",
)
"""Columns of a per-frame trace row (a trace file's columns, :attr:`walker.testing.Walked.trace`):

* ``frame``, ``t_s``: the frame (from 0) and its time;
* ``phys_x``, ``phys_y``, ``phys_heading_rad``, ``virt_x``, ``virt_y``, ``virt_heading_rad``: the
  user's poses at the frame's end;
* ``mode``: 0 walking, 1 turning on the spot, 2 resetting, 3 standing still;
* ``g_r``, ``g_t``, ``curvature_rad_per_s``: the rotation and translation gains and the
  curvature applied in the frame;
* ``reset_started``: 1 if a reset starts at the frame's end;
* ``contact_body_static``, ``contact_body_moving``, ``contact_buffer``,
  ``contact_virtual_body``, ``contact_virtual_buffer``: pymunk's answers at the frame's end, 1 or
  0 (:data:`CONTACT_NAMES`): the body circle overlaps a wall or static obstacle / a moving
  obstacle or another user; the buffer circle touches anything; the same in the virtual world.
"""


@njit(cache=True)
def prepare_frame(s, c, authors, tracked):
    """Timer management and the next entry of every live slot (docs/model.md#frame-loop).

    Reset entries (queued by :func:`start_resets`) come before the path's entries. ``decide[b]``
    is true where the controller must be asked (normal mode). With ``authors``
    (``c.authors``: ``simulation.arithmetic: authors``) the virtual turn dθ is measured as the authors'
    ``user_state::step`` does, in float32 (:func:`walker.geometry.float32.virtual_turn_f32`): for
    two float32 entry headings it is then exactly their dθ (docs/model.md#arithmetic).
    ``authors`` None: float64; None rather than False because numba prunes ``authors is not
    None`` at compile time for a None-typed argument (not for a struct's field: the switches are
    arguments), so float64 runs never compile the float32 branch. With ``tracked``
    (``c.tracked``) the motion is the tracked pose's instead (:func:`_tracked_delta`).
    """
    cursor, decide, delta, entries, entry = s.cursor, s.decide, s.delta, s.entries, s.entry
    from_path, live, mode, post_dyn, prev = s.from_path, s.live, s.mode, s.post_dyn, s.prev
    q_len, q_pos, queue, reset_timer, turn_left = s.q_len, s.q_pos, s.queue, s.reset_timer, s.turn_left
    for b in range(live.shape[0]):
        if not live[b]:
            decide[b] = False
            continue
        if mode[b] == MODE_RESET:
            if tracked is not None and tracked:  # pruned at compile time when None
                if turn_left[b, 0] <= TURN_DONE_RAD:
                    mode[b] = MODE_OK
            elif reset_timer[b] != 0:
                reset_timer[b] -= 1
            else:
                mode[b] = MODE_OK
        elif post_dyn[b] > 0:
            post_dyn[b] -= 1
        decide[b] = mode[b] == MODE_OK
        if tracked is not None and tracked:
            _tracked_delta(b, s)
            continue
        if q_pos[b] < q_len[b]:
            j = q_pos[b]
            for i in range(3):
                entry[b, i] = queue[b, j, i]
            from_path[b] = False
        else:
            j = cursor[b]
            for i in range(3):
                entry[b, i] = entries[b, j, i]
            from_path[b] = True
        delta[b, 0] = entry[b, 0] - prev[b, 0]
        delta[b, 1] = entry[b, 1] - prev[b, 1]
        if authors is not None and authors:  # pruned at compile time when None
            delta[b, 2] = virtual_turn_f32(np.float32(prev[b, 2]), np.float32(entry[b, 2]))
        else:
            delta[b, 2] = signed_angle(math.cos(prev[b, 2]), math.sin(prev[b, 2]),
                                         math.cos(entry[b, 2]), math.sin(entry[b, 2]))


@njit(cache=True)
def _tracked_delta(b, s):
    """A tracking driver's frame (docs/drivers.md): the virtual motion the tracked physical motion
    would be without redirection (the physical step turned into the virtual frame, the same turn)
    in ``delta``, and ``entry`` the virtual pose it leads to. Controllers decide on it as on a
    path's next entry."""
    delta, entry, from_path, phys, tracked = s.delta, s.entry, s.from_path, s.phys, s.tracked
    virt = s.virt
    dx = tracked[b, 0] - phys[b, 0]
    dy = tracked[b, 1] - phys[b, 1]
    dth = signed_angle(math.cos(phys[b, 2]), math.sin(phys[b, 2]),
                       math.cos(tracked[b, 2]), math.sin(tracked[b, 2]))
    rot = virt[b, 2] - phys[b, 2]
    cr = math.cos(rot)
    sr = math.sin(rot)
    delta[b, 0] = cr * dx - sr * dy
    delta[b, 1] = sr * dx + cr * dy
    delta[b, 2] = dth
    entry[b, 0] = virt[b, 0] + delta[b, 0]
    entry[b, 1] = virt[b, 1] + delta[b, 1]
    entry[b, 2] = wrap_angle(virt[b, 2] + dth)
    from_path[b] = False


@njit(cache=True)
def advance_moving(s, e, c):
    """Environment step of the moving obstacles of ``e`` (docs/model.md#moving-obstacles).

    SYNC_FRAME obstacles take the next track point unless paused (they hold the last point, or
    start over when ``loop``). ``still`` counts the frames of the current pause (restarts
    included); when it reaches ``c.max_still`` the obstacle walks on and cannot pause again for
    ``c.walk_after`` frames (``cool``; docs/model.md#moving-pause), and ``released[b]`` counts it.
    SYNC_PATH obstacles sit where their track says after the entries the user will have consumed
    at the end of this frame, so they freeze with the virtual world during resets and stay
    collision-free with the user's ORCA path (docs/model.md#orca).
    """
    centres, cool, idx, loop, old_centres = e.centres, e.cool, e.idx, e.loop, e.old_centres
    pause, released, still, sync, track_len = e.pause, e.released, e.still, e.sync, e.track_len
    tracks, cursor, from_path, live = e.tracks, s.cursor, s.from_path, s.live
    for b in range(live.shape[0]):
        if not live[b]:
            continue
        for k in range(e.k):
            if sync[k] == SYNC_USER:
                continue
            old_centres[b, k, 0] = centres[b, k, 0]
            old_centres[b, k, 1] = centres[b, k, 1]
            n = track_len[b, k]
            if sync[k] == SYNC_PATH:
                j = cursor[b] + (1 if from_path[b] else 0)
                if j > n - 1:
                    j = n - 1
            else:
                if pause[b, k] > 0:
                    pause[b, k] -= 1
                    still[b, k] += 1
                    if still[b, k] >= c.max_still:
                        pause[b, k] = 0
                        cool[b, k] = c.walk_after
                        released[b] += 1
                    continue
                still[b, k] = 0
                if cool[b, k] > 0:
                    cool[b, k] -= 1
                j = idx[b, k]
                nxt = j + 1
                if nxt >= n:
                    nxt = 0 if loop[k] else n - 1
                idx[b, k] = nxt
            centres[b, k, 0] = tracks[b, k, j, 0]
            centres[b, k, 1] = tracks[b, k, j, 1]


@njit(cache=True)
def place_users(sel, s, pm, c, set_old):
    """Put the other users' bodies of the slots with ``sel[b]`` where those users are now (slot
    ``others[b, j]`` is body ``c.first_body + j`` of slot b), their polygons too, and the
    observation's ``others_pose`` / ``others_present``; a user who has left is parked far outside
    the room. With ``set_old`` the bodies' previous centres are kept as ``old_centres`` first (the
    pymunk step moves them from there)."""
    pm_centres, pm_old_centres, live, others = pm.centres, pm.old_centres, s.live, s.others
    others_pose, others_present, phys = s.others_pose, s.others_present, s.phys
    for b in range(sel.shape[0]):
        if not sel[b]:
            continue
        for j in range(others.shape[1]):
            k = c.first_body + j
            if set_old:
                pm_old_centres[b, k, 0] = pm_centres[b, k, 0]
                pm_old_centres[b, k, 1] = pm_centres[b, k, 1]
            o = others[b, j]
            if live[o]:
                pm_centres[b, k, 0] = phys[o, 0]
                pm_centres[b, k, 1] = phys[o, 1]
            else:
                pm_centres[b, k, 0] = c.park_x
                pm_centres[b, k, 1] = c.park_y
    place_moving(sel, pm)
    for b in range(sel.shape[0]):
        for j in range(others.shape[1]):
            o = others[b, j]
            for i in range(3):
                others_pose[b, j, i] = phys[o, i]
            others_present[b, j] = live[o]


@njit(cache=True)
def place_moving(sel, e):
    """Rewrite the moving obstacles' polygons of the slots with ``sel[b]``
    (:func:`walker.world.place_polygon`, docs/model.md#moving-obstacles)."""
    centres, radii, ring_xy, segs, sides = e.centres, e.radii, e.ring_xy, e.segs, e.sides
    if e.k == 0:
        return
    unit = np.empty((int(sides.max()), 2))  # a polygon's unit vertices, the same for every slot
    s0 = e.geo.n_static_segs
    v0 = e.geo.ring_static
    for k in range(e.k):
        n = sides[k]
        unit_polygon(n, unit)
        for b in range(sel.shape[0]):
            if sel[b]:
                place_polygon(segs[b], ring_xy[b], centres[b, k, 0], centres[b, k, 1],
                              radii[k], unit, n, s0, v0)
        s0 += n
        v0 += n


@njit(cache=True)
def _motion_f32(b, s, c):
    """The authors' pose update (``user_state::step``, ``src/user_state.cpp`` at 1978288) in
    float32, for slot b.

    Their heading is kept as they keep it (``fmod(θ, 2π)`` after a redirected or reset turn,
    negative values included, unwrapped otherwise; a freeze-turn's fixed ``reset_turn`` per reset
    frame is added in float32 too); a turning frame with rotation gain exactly 1
    is their "no redirection" unit, whose turn is not followed by the ``fmod`` (the bundled
    controllers' redirected turns never have gain 1). Gains arrive as float32 values.

    The step ``x_off = cos(θ)·dpos`` calls an unqualified ``cos`` of a float, which resolves
    differently in different builds of the same file: ``c.authors_double_cos`` is C's double
    ``cos``, the product then taken in double and rounded once (their ARC build); otherwise
    ``cosf`` and a float product (their Vis-Poly build). Each matches its own trace step for step.
    """
    decide, s_delta, s_entry, g_curv, g_rot = s.decide, s.delta, s.entry, s.g_curv, s.g_rot
    g_trans, s_phys, reset_gain, reset_turn = s.g_trans, s.phys, s.reset_gain, s.reset_turn
    s_virt = s.virt
    f32 = np.float32
    delta, phys, virt, entry = s_delta, s_phys, s_virt, s_entry
    dx = f32(delta[b, 0])
    dy = f32(delta[b, 1])
    dpos = math.sqrt(dx * dx + dy * dy)
    dth = f32(delta[b, 2])
    th = f32(phys[b, 2])
    two_pi = TWO_PI_F32
    if decide[b]:
        g = f32(g_rot[b])
        if dth != 0.0:
            th = th + dth * g
            if g != 1.0:
                th = fmod_f32(th, two_pi)
        if dpos != 0.0:
            dpos = dpos * f32(g_trans[b])
            if g_curv[b] != 0.0:
                th = th + f32(c.dt) * f32(g_curv[b])
        virt[b, 0] = entry[b, 0]
        virt[b, 1] = entry[b, 1]
        virt[b, 2] = fmod_f32(f32(entry[b, 2]), two_pi)
    else:
        th = fmod_f32(th + dth * f32(reset_gain[b]) + f32(reset_turn[b]), two_pi)
    if c.authors_double_cos:
        td = np.float64(th)
        phys[b, 0] = f32(phys[b, 0]) + f32(math.cos(td) * np.float64(dpos))
        phys[b, 1] = f32(phys[b, 1]) + f32(math.sin(td) * np.float64(dpos))
    else:
        phys[b, 0] = f32(phys[b, 0]) + math.cos(th) * dpos
        phys[b, 1] = f32(phys[b, 1]) + math.sin(th) * dpos
    phys[b, 2] = th


@njit(cache=True)
def _tracked_motion(b, s, c):
    """A tracking driver's pose update (docs/drivers.md): the physical pose is the tracked one;
    the virtual pose follows it through the gains, the inverse of :func:`apply_motion`'s walker
    (the virtual turn is the physical turn less the curvature, over the rotation gain; the
    virtual step the physical one over the translation gain, turned into the virtual frame).
    Resetting: the virtual position holds, its heading turns the physical turn over the reset
    gain (none for the freeze-turn), and ``turn_left[b, 0]`` shrinks by the physical turn made in
    the reset's direction (``turn_left[b, 1]``, ±1; :func:`start_resets`)."""
    decide, delta, g_curv, g_rot, g_trans = s.decide, s.delta, s.g_curv, s.g_rot, s.g_trans
    phys, reset_gain, tracked, turn_left, virt = s.phys, s.reset_gain, s.tracked, s.turn_left, s.virt
    dx = tracked[b, 0] - phys[b, 0]
    dy = tracked[b, 1] - phys[b, 1]
    dth = delta[b, 2]
    th_p = wrap_angle(tracked[b, 2])
    if decide[b]:
        turn = dth
        if dx != 0.0 or dy != 0.0:
            turn -= g_curv[b] * c.dt
        turn = turn / g_rot[b] if g_rot[b] != 0.0 else 0.0
        th_v = virt[b, 2] + turn
        g_t = g_trans[b] if g_trans[b] != 0.0 else 1.0
        rot = th_v - th_p
        cr = math.cos(rot)
        sr = math.sin(rot)
        virt[b, 0] += (cr * dx - sr * dy) / g_t
        virt[b, 1] += (sr * dx + cr * dy) / g_t
        virt[b, 2] = wrap_angle(th_v)
    else:
        if reset_gain[b] > 0.0:
            virt[b, 2] = wrap_angle(virt[b, 2] + dth / reset_gain[b])
        turn_left[b, 0] -= dth * turn_left[b, 1]
    phys[b, 0] = tracked[b, 0]
    phys[b, 1] = tracked[b, 1]
    phys[b, 2] = th_p


@njit(cache=True)
def apply_motion(s, c, authors, tracked):
    """Pose update of every live slot (docs/model.md#gains).

    Normal mode: the virtual pose becomes the entry; the physical heading turns ``g_rot·dθ``
    (turning frames), then on walking frames the curvature rate turns it ``curv·dt`` before the
    step of ``g_trans·|Δp|`` along the new heading. Reset mode: the physical heading turns
    ``reset_gain·dθ + reset_turn`` (the freeze-turn's fixed turn per frame) and the virtual pose
    stays frozen (docs/model.md#reset-execution). With ``authors`` (``c.authors``:
    ``simulation.arithmetic: authors``) the same update in the authors' float32
    (:func:`_motion_f32`, docs/model.md#arithmetic); with ``tracked``, :func:`_tracked_motion`.
    The switches are True or None, as in :func:`prepare_frame`.
    """
    delta, phys, virt = s.delta, s.phys, s.virt
    decide, entry, g_curv, g_rot, g_trans = s.decide, s.entry, s.g_curv, s.g_rot, s.g_trans
    live, old_phys, old_virt, reset_gain = s.live, s.old_phys, s.old_virt, s.reset_gain
    reset_turn = s.reset_turn
    for b in range(live.shape[0]):
        if not live[b]:
            continue
        for i in range(3):
            old_phys[b, i] = phys[b, i]
            old_virt[b, i] = virt[b, i]
        if tracked is not None and tracked:  # pruned at compile time when None
            _tracked_motion(b, s, c)
            continue
        if authors is not None and authors:  # pruned at compile time when None
            _motion_f32(b, s, c)
            continue
        dth = delta[b, 2]
        dpos = math.hypot(delta[b, 0], delta[b, 1])
        th = phys[b, 2]
        if decide[b]:
            if dth != 0.0:
                th += g_rot[b] * dth
            if dpos != 0.0:
                th += g_curv[b] * c.dt
                d = g_trans[b] * dpos
                phys[b, 0] += d * math.cos(th)
                phys[b, 1] += d * math.sin(th)
            virt[b, 0] = entry[b, 0]
            virt[b, 1] = entry[b, 1]
            virt[b, 2] = wrap_angle(entry[b, 2])
        else:
            th += reset_gain[b] * dth + reset_turn[b]
            if dpos != 0.0:
                phys[b, 0] += dpos * math.cos(th)
                phys[b, 1] += dpos * math.sin(th)
        phys[b, 2] = wrap_angle(th)


@njit(cache=True)
def trigger_armed(mode, post_dyn, flag):
    """Whether a buffer contact can flag a reset this frame (docs/model.md#facing): not while
    resetting, in the frames after a reset at a moving obstacle, or with a reset already flagged."""
    return mode != MODE_RESET and post_dyn == 0 and not flag


# --- contacts (docs/model.md#contact-truth) ---------------------------------------------------------
C_BODY_STATIC = 0  # the body circle overlaps a wall or a static obstacle (physical)
C_BODY_MOVING = 1  # ... a moving obstacle or another user's body (physical)
C_BUFFER = 2  # the buffer circle touches anything (physical): what the reset trigger reads
C_VIRTUAL_BODY = 3  # the body circle overlaps virtual geometry, moving obstacles included
C_VIRTUAL_BUFFER = 4  # the buffer circle touches virtual geometry
N_CONTACTS = 5
CONTACT_NAMES = ("body_static", "body_moving", "buffer", "virtual_body", "virtual_buffer")
"""pymunk's answers per frame and slot, in the column order of ``contact`` arrays."""
ANSWER_NO = 0
ANSWER_YES = 1
ANSWER_ASK = 2  # only pymunk can tell (the loop then steps the space)
D_STATIC, D_MOVING, D_VIRTUAL_STATIC, D_VIRTUAL_MOVING = 0, 1, 2, 3  # columns of ``dist``


@njit(cache=True)
def moving_clearance(px, py, segs, ring_xy, ring_off, n_static_segs, n_static_rings, n_rings,
                     radii):
    """The centre's signed distance to the nearest moving polygon (moving ring k's edges follow
    the static ones in ring order): negative inside one, ``inf`` without any.

    Moving polygon k is regular of circumradius ``radii[k]``
    (:class:`walker.geometry.MovingPolygons`), so every point of it is within r of its centre c
    and its distance from p is at least |p - c| - r: a polygon whose bound exceeds the nearest
    distance found by more than :data:`walker.geometry.PRUNE_MARGIN_M` cannot be nearer and is
    not measured, and p farther than r from c is outside it (the same answer as measuring every
    edge)."""
    dm = np.inf
    e = n_static_segs
    for k in range(n_static_rings, n_rings):
        a = ring_off[k]
        n = ring_off[k + 1] - a
        r = radii[k - n_static_rings]
        cx, cy = placed_polygon_centre(ring_xy, a, r)
        bound = math.hypot(px - cx, py - cy) - r - PRUNE_MARGIN_M
        if bound > dm:
            e += n
            continue
        d = clearance_range(px, py, segs, e, e + n)
        if bound <= 0.0 and point_in_ring(px, py, ring_xy, a, a + n):
            d = -d
        if d < dm:
            dm = d
        e += n
    return dm


@njit(cache=True)
def signed_clearances(px, py, segs, ring_xy, ring_off, n_static_segs, n_static_rings, n_rings,
                      radii):
    """The centre's signed distances ``(static, moving)`` (docs/model.md#contact-truth): to the
    static solid (walls and static obstacles) and to the nearest moving polygon
    (:func:`moving_clearance`), negative where the centre is inside it (beyond a wall, inside an
    obstacle or a moving polygon)."""
    ds = clearance_range(px, py, segs, 0, n_static_segs)
    if not is_legal(px, py, ring_xy, ring_off, n_static_rings):
        ds = -ds
    return ds, moving_clearance(px, py, segs, ring_xy, ring_off, n_static_segs, n_static_rings,
                                n_rings, radii)


@njit(cache=True)
def measure(sel, xy, e, dist, col, use_index):
    """:func:`signed_clearances` of the slots with ``sel[b]`` at ``xy[b]`` in environment ``e``
    into ``dist[b, col]`` and ``dist[b, col + 1]``; with ``use_index`` (``e.use_index``) the
    static part through the visibility index (a big world, docs/visindex.md#engine; the same
    distances). ``use_index`` None compiles only the sweeps
    (:class:`walker.geometry.visindex.EngineIndex`)."""
    h, ring_xy, segs, g, ix, radii = e.h, e.ring_xy, e.segs, e.geo, e.ix, e.radii
    for b in range(sel.shape[0]):
        if not sel[b]:
            continue
        px = xy[b, 0]
        py = xy[b, 1]
        if use_index is not None and use_index:  # pruned at compile time when None
            ds = index_clearance(px, py, ix, segs[b], g.n_static_segs)
            if not index_free(px, py, ix, h):
                ds = -ds
            dist[b, col] = ds
            dist[b, col + 1] = moving_clearance(px, py, segs[b], ring_xy[b], g.ring_off,
                                                g.n_static_segs, g.n_static_rings, g.n_rings,
                                                radii)
        else:
            dist[b, col], dist[b, col + 1] = signed_clearances(
                px, py, segs[b], ring_xy[b], g.ring_off, g.n_static_segs, g.n_static_rings,
                g.n_rings, radii)


@njit(cache=True, inline="always")
def _answer(s, radius, margin):
    if s < radius - margin:
        return ANSWER_YES
    if s > radius + margin:
        return ANSWER_NO
    return ANSWER_ASK


@njit(cache=True)
def classify(sel, s, c, reference):
    """What pymunk would answer (docs/model.md#fused-loop), for the slots with ``sel[b]``, from the
    signed distances ``s.dist``: a circle of radius R around the centre overlaps what lies at
    signed distance d when d < R; :data:`ANSWER_YES` where d < R − ``c.margin_m``,
    :data:`ANSWER_NO` where d > R + ``c.margin_m``, :data:`ANSWER_ASK` between (pymunk decides).
    With ``reference`` every answer is :data:`ANSWER_ASK` (pymunk answers every contact: the
    reference the classification is tested against). ``s.need[0]`` / ``s.need[1]`` are set when
    some physical / virtual answer is :data:`ANSWER_ASK`."""
    code, dist, need = s.code, s.dist, s.need
    need[0] = False
    need[1] = False
    for b in range(sel.shape[0]):
        if not sel[b]:
            continue
        if reference:
            for i in range(N_CONTACTS):
                code[b, i] = ANSWER_ASK
            need[0] = True
            need[1] = True
            continue
        ps = dist[b, D_STATIC]
        pm = dist[b, D_MOVING]
        vs = min(dist[b, D_VIRTUAL_STATIC], dist[b, D_VIRTUAL_MOVING])
        code[b, C_BODY_STATIC] = _answer(ps, c.radius_m, c.margin_m)
        code[b, C_BODY_MOVING] = _answer(pm, c.radius_m, c.margin_m)
        code[b, C_BUFFER] = _answer(min(ps, pm), c.trigger_m, c.margin_m)
        code[b, C_VIRTUAL_BODY] = _answer(vs, c.radius_m, c.margin_m)
        code[b, C_VIRTUAL_BUFFER] = _answer(vs, c.trigger_m, c.margin_m)
        for i in range(C_VIRTUAL_BODY):
            if code[b, i] == ANSWER_ASK:
                need[0] = True
        for i in range(C_VIRTUAL_BODY, N_CONTACTS):
            if code[b, i] == ANSWER_ASK:
                need[1] = True


@njit(cache=True)
def resolve(sel, s):
    """The contacts of the slots with ``sel[b]``: the certain answers of ``s.code``, pymunk's
    (``s.pymunk``, written by the caller after stepping the space) where it said ASK."""
    code, contact, pymunk = s.code, s.contact, s.pymunk
    for b in range(sel.shape[0]):
        if not sel[b]:
            continue
        for i in range(N_CONTACTS):
            a = code[b, i]
            contact[b, i] = pymunk[b, i] if a == ANSWER_ASK else a == ANSWER_YES


@njit(cache=True)
def nearest_solid(px, py, segs, ring_xy, e):
    """The nearest object of environment ``e`` to p (one slot's ``segs`` and ``ring_xy``),
    containment first: ``(object, segment, distance)``.

    A moving polygon whose inside holds p is the nearest (distance 0, its nearest edge): a body
    inside a moving obstacle wider than itself is farther than its radius from every edge, yet in
    contact (docs/model.md#contact-truth). Otherwise :func:`walker.geometry.nearest_object`."""
    ring_off = e.ring_off
    j = e.n_static_segs
    for k in range(e.n_static_rings, e.n_rings):
        a = ring_off[k]
        n = ring_off[k + 1] - a
        if point_in_ring(px, py, ring_xy, a, a + n):
            best_s = j
            best_d = np.inf
            for i in range(j, j + n):
                d = point_segment_distance(px, py, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3])
                if d < best_d:
                    best_d = d
                    best_s = i
            return e.seg_obj[best_s], best_s, 0.0
        j += n
    return nearest_object(px, py, segs, e.seg_obj, e.n_segs)


@njit(cache=True)
def trigger_fires(x, y, heading, segs, ring_xy, e, corner_normal):
    """The reset trigger's rule once the buffer of a user at (x, y) heading ``heading`` touches
    physical geometry (environment ``e``, one slot's ``segs`` and ``ring_xy``;
    docs/model.md#facing): the nearest object (:func:`nearest_solid`) moves (a moving obstacle
    or another user), or the user heads into its nearest edge (heading·n < 0, n its facing
    normal)."""
    obj, i, _ = nearest_solid(x, y, segs, ring_xy, e)
    if obj < 0:
        return False
    if e.obj_kind[obj] >= _MOVING:  # a moving obstacle or another user
        return True
    nx, ny = facing_normal(x, y, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3], corner_normal)
    return math.cos(heading) * nx + math.sin(heading) * ny < 0.0


@njit(cache=True)
def undo_frame(s, pm, c, tracked):
    """After the physics step, part one: undo or consume (docs/model.md#contact).

    * Undo (poses restored, entry kept, a reset flagged; ``s.bad[b]``). ``c.body`` (the default
      rules): a step at whose end the body circle overlaps a wall or a static obstacle
      (``contact[b, C_BODY_STATIC]``, pymunk's answer) or whose centre path crosses one of their
      edges; moving obstacles never undo a step, since undoing it cannot move the user out of
      their way. Otherwise the authors' check: the centre path crosses an edge or the centre ends
      at an illegal position (inside a wall or any obstacle, moving ones included: the first
      ``c.solid_segs`` edges and ``c.solid_rings`` rings). Other users' bodies, which come last,
      never undo a step.
    * Otherwise the entry is consumed, the distances walked grow, and ``stall[b]`` (resets since
      the user last advanced along the path, a watchdog) restarts.
    * With a tracking driver (``tracked``, True or None) nobody can be put back: a step that would be undone
      counts in ``undone`` and flags a reset, and the tracked pose stands.
    """
    old_phys, phys, geo = s.old_phys, s.phys, pm.geo
    pm_ring_xy, pm_segs, s_bad, contact, cursor = pm.ring_xy, pm.segs, s.bad, s.contact, s.cursor
    dist, entry, flag, frames, from_path, live = s.dist, s.entry, s.flag, s.frames, s.from_path, s.live
    old_virt, pdist, prev, q_pos, stall = s.old_virt, s.pdist, s.prev, s.q_pos, s.stall
    undone, vdist, virt = s.undone, s.vdist, s.virt
    for b in range(live.shape[0]):
        s_bad[b] = False
        if not live[b]:
            continue
        px = phys[b, 0]
        py = phys[b, 1]
        ox = old_phys[b, 0]
        oy = old_phys[b, 1]
        moved = px != ox or py != oy
        segs = pm_segs[b]
        if c.body:
            bad = contact[b, C_BODY_STATIC]
            # the centre can have crossed an edge only if that edge is within the step's length
            n_cross = geo.n_static_segs if moved and math.hypot(px - ox, py - oy) >= dist[
                b, D_STATIC] else 0
        else:
            bad = not is_legal(px, py, pm_ring_xy[b], geo.ring_off, c.solid_rings)
            n_cross = c.solid_segs if moved else 0
        if not bad:
            for i in range(n_cross):
                if segments_intersect(ox, oy, px, py, segs[i, 0], segs[i, 1], segs[i, 2],
                                      segs[i, 3]):
                    bad = True
                    break
        if bad and (tracked is None or not tracked):  # pruned at compile time when None
            for i in range(3):
                phys[b, i] = old_phys[b, i]
                virt[b, i] = old_virt[b, i]
            flag[b] = True
            undone[b] += 1
            s_bad[b] = True
        elif tracked is not None and tracked:
            if bad:
                flag[b] = True
                undone[b] += 1
            else:
                stall[b] = 0
            vdist[b] += math.hypot(virt[b, 0] - old_virt[b, 0],
                                     virt[b, 1] - old_virt[b, 1])
            pdist[b] += math.hypot(px - ox, py - oy)
        else:
            if from_path[b]:
                cursor[b] += 1
                stall[b] = 0
                vdist[b] += math.hypot(entry[b, 0] - prev[b, 0],
                                         entry[b, 1] - prev[b, 1])
            else:
                q_pos[b] += 1
            pdist[b] += math.hypot(px - ox, py - oy)
            for i in range(3):
                prev[b, i] = entry[b, i]
        frames[b] += 1


@njit(cache=True)
def affected_groups(s, users):
    """``s.affected[b]``: a slot of a trial (its ``users`` consecutive slots) in which some
    user's step was undone this frame; their end-of-frame state differs from the stepped one, so
    their contacts are asked again there. True if any slot is."""
    affected, bad, live = s.affected, s.bad, s.live
    anyone = False
    for g in range(0, live.shape[0], users):
        hit = False
        for b in range(g, g + users):
            hit = hit or (live[b] and bad[b])
        for b in range(g, g + users):
            affected[b] = hit and live[b]
        anyone = anyone or hit
    return anyone


@njit(cache=True)
def end_frame(s, pm, c):
    """After the physics step, part two: contacts at the frame's end, the reset trigger
    (docs/model.md#contact-truth, docs/model.md#facing).

    * Contact: ``colliding[b]`` is whether the body overlaps any physical geometry (moving
      obstacles and other users included) at the end of the frame, pymunk's answer;
      ``collision_frames`` counts such frames and ``collisions`` the runs of them (contact
      events); ``vcontacts`` counts the frames whose body overlaps virtual geometry;
      ``clear_now[b]`` is the centre's distance to physical geometry (0 inside it).
    * A reset flagged in an earlier frame starts now (``start[b]``): the user has taken one more
      step first, as in the authors' loop. A reset forced by an undo starts in the undo frame
      itself, from the restored pose: the authors' pose update sets the trigger flag and their
      collision handling, later in the same frame, consumes it (``user::step`` in pasumi@c942b8e
      src/user.cpp runs ``state.step`` then ``handle_collisions``; the flag's setter is called
      ``trigger_reset_on_next_step``, but the reset starts in the same frame).
      (In reset mode, possible only with moving obstacles, the flag still waits for the reset to
      end; the authors would restart the reset.)
    * Otherwise, when the buffer touches physical geometry (pymunk's answer) and the trigger is
      armed, :func:`trigger_fires` flags a reset for the next frame.
    * ``done[b]`` when the path and the reset queue are exhausted.
    """
    contact, geo = s.contact, pm.geo
    pm_ring_xy, pm_segs, clear_now, colliding = pm.ring_xy, pm.segs, s.clear_now, s.colliding
    collision_frames, collisions, cursor, dist = s.collision_frames, s.collisions, s.cursor, s.dist
    done, flag, live, mode, n_entries, phys = s.done, s.flag, s.live, s.mode, s.n_entries, s.phys
    post_dyn, q_len, q_pos, reset_frames, start = s.post_dyn, s.q_len, s.q_pos, s.reset_frames, s.start
    vcontacts = s.vcontacts
    for b in range(live.shape[0]):
        start[b] = False
        done[b] = False
        if not live[b]:
            continue
        clear_now[b] = max(0.0, min(dist[b, D_STATIC], dist[b, D_MOVING]))
        hit = contact[b, C_BODY_STATIC] or contact[b, C_BODY_MOVING]
        if hit:
            collision_frames[b] += 1
            if not colliding[b]:
                collisions[b] += 1
        colliding[b] = hit
        if contact[b, C_VIRTUAL_BODY]:
            vcontacts[b] += 1
        if flag[b] and mode[b] != MODE_RESET:
            start[b] = True
            flag[b] = False
        elif contact[b, C_BUFFER] and trigger_armed(mode[b], post_dyn[b], flag[b]) and \
                trigger_fires(phys[b, 0], phys[b, 1], phys[b, 2], pm_segs[b],
                              pm_ring_xy[b], geo, c.corner_normal):
            flag[b] = True
        if mode[b] == MODE_RESET:
            reset_frames[b] += 1
        done[b] = (not start[b] and q_pos[b] >= q_len[b]
                     and cursor[b] >= n_entries[b])


@njit(cache=True)
def start_resets(slots, directions, dyn_nearest, t, r, authors):
    """Begin the resets of ``slots`` toward ``directions`` (len, 2) (docs/model.md#reset-execution);
    ``dyn_nearest[i]``: the nearest object at the reset's start moves; ``t`` the
    :class:`~walker.simulation.state.ResetArrays`.

    The virtual world turns 360° at the turn speed (``r.n_turn`` entries plus the final one
    that the controller redirects), in the same direction as the physical turn, which goes the long
    way round to the target (``c = −sign(a)·(2π − |a|)``) with gain ``|c|/2π``. With
    ``r.antiparallel_fix`` a target exactly behind the user (signed angle 0 by the authors'
    convention) is treated as |a| = π instead of leaving the user facing the wall
    (docs/differences.md#antiparallel). Moving obstacles pause (virtual: the frozen window;
    physical: longer, docs/model.md#moving-pause); a physical one that has just stood still for its
    longest run walks on first (``cool``, see :func:`advance_moving`).

    With ``r.exact`` (docs/model.md#exact-turn) the last queued entry is played in reset mode too
    (one more reset frame), so the controller redirects none of the turn and the physical turn
    ends exactly at the target.

    With ``r.freeze`` (the freeze-turn, docs/model.md#freeze) the virtual world holds still
    instead: the user turns physically the short way to the target at the turn speed
    (``reset_turn`` per reset frame, in ``ceil(|a|/δ)`` frames), and every queued entry is the
    frozen virtual pose.

    With ``authors`` (``r.authors``, True or None) the turn is computed as the authors'
    ``resetter::reorient_to_target`` does, in float32 (``simulation.arithmetic: authors``,
    docs/model.md#arithmetic): the angle to
    ``normalize((p + d) − p)``, the complement and the gain in float32, and the queued headings
    accumulated from ``fmod(θ_entry, 2π)`` (of the last consumed entry, ``prev``) with
    ``clamp_rotation`` in float32, ``r.authors_turn_step`` (float32 ``angle_per_dt``) per frame.
    The freeze-turn, not the authors', stays in float64.

    ``turn_left[b]`` gets the physical turn's size and direction (±1): the turn a person with a
    tracking driver is asked to make (docs/drivers.md).
    """
    phys, queue, virt = t.phys, t.queue, t.virt
    pm_cool, pm_pause, mode, post_dyn, prev = t.pm_cool, t.pm_pause, t.mode, t.post_dyn, t.prev
    q_len, q_pos, reset_frames, reset_gain = t.q_len, t.q_pos, t.reset_frames, t.reset_gain
    reset_timer, reset_turn, resets, stall = t.reset_timer, t.reset_turn, t.resets, t.stall
    turn_left, vm_pause = t.turn_left, t.vm_pause
    n_turn_frames, turn_step = r.n_turn, r.turn_step
    for i in range(slots.shape[0]):
        b = slots[i]
        dx = directions[i, 0]
        dy = directions[i, 1]
        n = n_turn_frames
        if r.freeze:
            hx = math.cos(phys[b, 2])
            hy = math.sin(phys[b, 2])
            a = signed_angle(hx, hy, dx, dy)
            if r.antiparallel_fix and a == 0.0 and hx * dx + hy * dy < 0.0:
                a = math.pi
            n = max(1, int(math.ceil(abs(a) / turn_step - 1e-12)))
            reset_gain[b] = 0.0
            reset_turn[b] = a / n
            turn = a
            for j in range(n + 1):
                queue[b, j, 2] = virt[b, 2]
        elif authors is not None and authors:  # pruned at compile time when None
            reset_turn[b] = 0.0
            px = np.float32(phys[b, 0])
            py = np.float32(phys[b, 1])
            tx = np.float32(px + np.float32(dx)) - px  # normalize(target - phys_pos), target = p + d
            ty = np.float32(py + np.float32(dy)) - py
            ll = math.sqrt(tx * tx + ty * ty)
            if ll != 0.0:
                tx = tx / ll
                ty = ty / ll
            hx, hy = rad_2_vec_f32(np.float32(phys[b, 2]))
            a32 = signed_angle_f32(hx, hy, tx, ty)
            if r.antiparallel_fix and a32 == 0.0 and hx * tx + hy * ty < 0.0:
                a32 = np.float32(math.pi)
            sa = 1.0 if a32 > 0.0 else (-1.0 if a32 < 0.0 else 0.0)
            c32 = (TWO_PI_F32 - abs(a32)) * np.float32(-sa)
            reset_gain[b] = abs(c32) / TWO_PI_F32
            turn = float(c32)
            sc = 1.0 if c32 > 0.0 else (-1.0 if c32 < 0.0 else 0.0)
            step32 = np.float32(r.authors_turn_step) * np.float32(sc) * np.float32(-1.0)
            h32 = fmod_f32(np.float32(prev[b, 2]), TWO_PI_F32)
            queue[b, n, 2] = h32
            for k in range(1, n + 1):
                h32 = clamp_rotation_f32(h32 + step32, TWO_PI_F32)
                queue[b, n - k, 2] = h32
        else:
            reset_turn[b] = 0.0
            hx = math.cos(phys[b, 2])
            hy = math.sin(phys[b, 2])
            a = signed_angle(hx, hy, dx, dy)
            if r.antiparallel_fix and a == 0.0 and hx * dx + hy * dy < 0.0:
                a = math.pi
            sa = 1.0 if a > 0.0 else (-1.0 if a < 0.0 else 0.0)
            c = -sa * (2.0 * math.pi - abs(a))
            reset_gain[b] = abs(c) / (2.0 * math.pi)
            turn = c
            sc = 1.0 if c > 0.0 else (-1.0 if c < 0.0 else 0.0)
            # h_0 = current virtual heading, h_k = h_{k-1} - sign(c)·δ; played back h_N ... h_0
            h = virt[b, 2]
            queue[b, n, 2] = h
            for k in range(1, n + 1):
                h = h - sc * turn_step
                h = h % (2.0 * math.pi)
                queue[b, n - k, 2] = h
        for j in range(n + 1):
            queue[b, j, 0] = virt[b, 0]
            queue[b, j, 1] = virt[b, 1]
        turn_left[b, 0] = abs(turn)  # what a tracked person turns (_tracked_motion)
        turn_left[b, 1] = 1.0 if turn >= 0.0 else -1.0
        q_pos[b] = 0
        q_len[b] = n + 1
        mode[b] = MODE_RESET
        reset_timer[b] = n + 1 if r.exact and not r.freeze else n
        resets[b] += 1
        stall[b] += 1
        reset_frames[b] += 1  # the start frame already counts as resetting (docs/model.md#reset-execution)
        if dyn_nearest[i]:
            post_dyn[b] = r.post_dyn_frames
        for k in range(vm_pause.shape[1]):
            vm_pause[b, k] = n + r.pause_v_extra
        for k in range(pm_pause.shape[1]):
            if pm_cool[b, k] == 0:
                pm_pause[b, k] = n + r.pause_p_extra


# columns of the per-slot metric accumulator (record_metrics; walker.simulation.sim reads them)
M_TRANS_M, M_ROT_RAD, M_CURV_RAD = 0, 1, 2  # injected translation / rotation by gain / curvature
M_N_WALK, M_SUM_GT, M_MIN_GT, M_MAX_GT = 3, 4, 5, 6
M_N_TURN, M_SUM_GR, M_MIN_GR, M_MAX_GR = 7, 8, 9, 10
M_SUM_CURV, M_MIN_CURV, M_MAX_CURV = 11, 12, 13  # |rate|, and the signed extremes (rad/s)
M_SUM_CLEAR, M_SUM_CENTRE, M_MAX_CENTRE = 14, 15, 16
METRIC_SLOTS = 17


@njit(cache=True)
def record_metrics(s, c):
    """Accumulate each live slot's per-trial metrics after the frame (docs/model.md#metrics).

    On a redirected (normal-mode) frame whose step was accepted (not undone): the injected
    translation ``|g_t − 1|·|Δp|`` and the gain's statistics on walking frames, the rotation from
    the rotation gain ``|g_r − 1|·|dθ|`` on turning frames, the rotation from curvature
    ``|rate|·dt`` on walking frames. Every frame: the distance to the nearest physical geometry
    and to the room's centre (``c.cx``, ``c.cy``; its sum and its largest value). Resets are not
    redirection and are left out.
    """
    acc, phys = s.acc, s.phys
    bad, clear_now, decide, delta, g_curv = s.bad, s.clear_now, s.decide, s.delta, s.g_curv
    g_rot, g_trans, live = s.g_rot, s.g_trans, s.live
    for b in range(live.shape[0]):
        if not live[b]:
            continue
        acc[b, M_SUM_CLEAR] += clear_now[b]
        centre = math.hypot(phys[b, 0] - c.cx, phys[b, 1] - c.cy)
        acc[b, M_SUM_CENTRE] += centre
        acc[b, M_MAX_CENTRE] = max(acc[b, M_MAX_CENTRE], centre)
        if not decide[b] or bad[b]:
            continue
        dth = delta[b, 2]
        dpos = math.hypot(delta[b, 0], delta[b, 1])
        if dth != 0.0:
            g = g_rot[b]
            acc[b, M_ROT_RAD] += abs(g - 1.0) * abs(dth)
            acc[b, M_N_TURN] += 1.0
            acc[b, M_SUM_GR] += g
            acc[b, M_MIN_GR] = min(acc[b, M_MIN_GR], g)
            acc[b, M_MAX_GR] = max(acc[b, M_MAX_GR], g)
        elif dpos != 0.0:
            g = g_trans[b]
            k = g_curv[b]
            acc[b, M_TRANS_M] += abs(g - 1.0) * dpos
            acc[b, M_CURV_RAD] += abs(k) * c.dt
            acc[b, M_N_WALK] += 1.0
            acc[b, M_SUM_GT] += g
            acc[b, M_MIN_GT] = min(acc[b, M_MIN_GT], g)
            acc[b, M_MAX_GT] = max(acc[b, M_MAX_GT], g)
            acc[b, M_SUM_CURV] += abs(k)
            acc[b, M_MIN_CURV] = min(acc[b, M_MIN_CURV], k)
            acc[b, M_MAX_CURV] = max(acc[b, M_MAX_CURV], k)


@njit(cache=True)
def hold_path_synced(back, s, vm):
    """Put the path-synchronised (SYNC_PATH) obstacles of the slots with ``back[b]`` (an undone
    step) where their tracks say after the consumed entries, and their polygons with them
    (docs/model.md#orca)."""
    cursor, vm_centres, vm_sync, vm_track_len = s.cursor, vm.centres, vm.sync, vm.track_len
    vm_tracks = vm.tracks
    any_synced = False
    for k in range(vm.k):
        if vm_sync[k] == SYNC_PATH:
            any_synced = True
    if not any_synced:
        return
    for b in range(back.shape[0]):
        if not back[b]:
            continue
        for k in range(vm.k):
            if vm_sync[k] != SYNC_PATH:
                continue
            j = min(cursor[b], vm_track_len[b, k] - 1)
            vm_centres[b, k, 0] = vm_tracks[b, k, j, 0]
            vm_centres[b, k, 1] = vm_tracks[b, k, j, 1]
    place_moving(back, vm)
