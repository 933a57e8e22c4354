"""Compiled kernels of one frame for a batch of trial slots (docs/model.md#frame-loop).

:mod:`walker.simulation.sim` calls them in this order every frame::

    prepare_frame     timers, next entry (reset queue first, then the path), virtual deltas
    advance_moving    moving obstacles: one step, or in step with the user's path entries
    controller.decide gains for the slots in normal mode (pre-update poses)
    apply_motion      new physical / virtual poses from the gains (docs/model.md#gains)
    BatchSpace.step   pymunk moves every body; its contacts are read after the step
    undo_frame        undo (docs/model.md#contact) or consume the entry
    (again)           a trial with an undone step: its contacts where its users end the frame
    end_frame         contacts counted, the reset trigger (docs/model.md#facing)
    policy            reset directions for the slots whose reset starts this frame
    start_resets      the virtual 360° turn with the long-way physical turn (docs/model.md#reset-execution)

All state lives in arrays over slots (the attributes of
:class:`walker.simulation.sim.BatchSimulation`, :class:`walker.simulation.fused.SlotArrays`); a
kernel touches only slots with ``live[b]`` (or a mask it is given). The fused loop
(:mod:`walker.simulation.fused`) runs the same kernels for many frames per call and steps pymunk
only where :func:`classify` cannot tell pymunk's answer (docs/model.md#fused-loop).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from walker.geometry import (
    clearance_range,
    facing_normal,
    is_legal,
    nearest_object,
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
from walker.world import ObjectKind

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
def prepare_frame(
    live, mode, reset_timer, post_dyn, cursor, n_entries, entries, q_pos, q_len, queue,
    prev, entry, delta, decide, from_path, authors=None,
):
    """Timer management and the next entry of every live slot (docs/model.md#frame-loop).

    Reset entries (queued by :func:`start_resets`) come before the path's entries. ``decide[b]``
    is true where the controller must be asked (normal mode). With ``authors`` (``simulation.
    arithmetic: authors``) the virtual turn dθ is measured as the authors' ``user_state::step``
    does, in float32 (:func:`walker.geometry.float32.virtual_turn_f32`): for two float32 entry
    headings it is then exactly their dθ (docs/model.md#arithmetic). ``authors`` None (or
    False): float64; None rather than False because numba prunes ``authors is not None`` at
    compile time for a None-typed argument, so float64 runs never compile the float32 branch.
    """
    for b in range(live.shape[0]):
        if not live[b]:
            decide[b] = False
            continue
        if mode[b] == MODE_RESET:
            if reset_timer[b] != 0:
                reset_timer[b] -= 1
            else:
                mode[b] = MODE_OK
        elif post_dyn[b] > 0:
            post_dyn[b] -= 1
        if q_pos[b] < q_len[b]:
            j = q_pos[b]
            entry[b, 0] = queue[b, j, 0]
            entry[b, 1] = queue[b, j, 1]
            entry[b, 2] = queue[b, j, 2]
            from_path[b] = False
        else:
            c = cursor[b]
            entry[b, 0] = entries[b, c, 0]
            entry[b, 1] = entries[b, c, 1]
            entry[b, 2] = entries[b, c, 2]
            from_path[b] = True
        delta[b, 0] = entry[b, 0] - prev[b, 0]
        delta[b, 1] = entry[b, 1] - prev[b, 1]
        if authors is not None and authors:  # pruned at compile time when None
            delta[b, 2] = virtual_turn_f32(np.float32(prev[b, 2]), np.float32(entry[b, 2]))
        else:
            delta[b, 2] = signed_angle(math.cos(prev[b, 2]), math.sin(prev[b, 2]),
                                       math.cos(entry[b, 2]), math.sin(entry[b, 2]))
        decide[b] = mode[b] == MODE_OK


@njit(cache=True)
def advance_moving(live, from_path, cursor, tracks, track_len, sync, loop, idx, pause, still,
                   cool, max_still, walk_after, centres, old_centres, released):
    """Environment step of the moving obstacles (docs/model.md#moving-obstacles).

    SYNC_FRAME obstacles take the next track point unless paused (they hold the last point, or
    start over when ``loop``). ``still`` counts the frames of the current pause (restarts
    included); when it reaches ``max_still`` the obstacle walks on and cannot pause again for
    ``walk_after`` frames (``cool``; docs/model.md#moving-pause), and ``released[b]`` counts it.
    SYNC_PATH obstacles sit where
    their track says after the entries the user will have consumed at the end of this frame, so
    they freeze with the virtual world during resets and stay collision-free with the user's ORCA
    path (docs/model.md#orca).
    """
    for b in range(live.shape[0]):
        if not live[b]:
            continue
        for k in range(tracks.shape[1]):
            if sync[k] == SYNC_USER:
                continue
            old_centres[b, k, 0] = centres[b, k, 0]
            old_centres[b, k, 1] = centres[b, k, 1]
            n = track_len[b, k]
            if sync[k] == SYNC_PATH:
                c = cursor[b] + (1 if from_path[b] else 0)
                if c > n - 1:
                    c = n - 1
            else:
                if pause[b, k] > 0:
                    pause[b, k] -= 1
                    still[b, k] += 1
                    if still[b, k] >= max_still:
                        pause[b, k] = 0
                        cool[b, k] = walk_after
                        released[b] += 1
                    continue
                still[b, k] = 0
                if cool[b, k] > 0:
                    cool[b, k] -= 1
                c = idx[b, k]
                nxt = c + 1
                if nxt >= n:
                    nxt = 0 if loop[k] else n - 1
                idx[b, k] = nxt
            centres[b, k, 0] = tracks[b, k, c, 0]
            centres[b, k, 1] = tracks[b, k, c, 1]


@njit(cache=True)
def place_users(live, phys, others, present, park_x, park_y, centres, old_centres, k0, set_old):
    """Put the other users' bodies of every live slot where those users are now (slot
    ``others[b, j]`` is body ``k0 + j`` of slot b); a user who has left is parked far outside the
    room. With ``set_old`` the bodies' previous centres are kept as ``old_centres`` first (the
    pymunk step moves them from there)."""
    for b in range(live.shape[0]):
        if not live[b]:
            continue
        for j in range(others.shape[1]):
            k = k0 + j
            if set_old:
                old_centres[b, k, 0] = centres[b, k, 0]
                old_centres[b, k, 1] = centres[b, k, 1]
            o = others[b, j]
            if present[o]:
                centres[b, k, 0] = phys[o, 0]
                centres[b, k, 1] = phys[o, 1]
            else:
                centres[b, k, 0] = park_x
                centres[b, k, 1] = park_y


@njit(cache=True)
def place_moving(live, centres, radii, sides, segs, ring_xy, n_static_segs, n_static_ring_vertices):
    """Rewrite the moving obstacles' polygons of every live slot (docs/model.md#moving-obstacles)."""
    if centres.shape[1] == 0:
        return
    unit = np.empty((int(sides.max()), 2))  # a polygon's unit vertices, the same for every slot
    s = n_static_segs
    v = n_static_ring_vertices
    for k in range(centres.shape[1]):
        n = sides[k]
        for j in range(n):
            a = 2.0 * math.pi * j / n
            unit[j, 0] = math.cos(a)
            unit[j, 1] = math.sin(a)
        for b in range(live.shape[0]):
            if not live[b]:
                continue
            for j in range(n):
                ring_xy[b, v + j, 0] = centres[b, k, 0] + radii[k] * unit[j, 0]
                ring_xy[b, v + j, 1] = centres[b, k, 1] + radii[k] * unit[j, 1]
            for j in range(n):  # clockwise edges keep free space on their left
                i0 = v + (n - j) % n
                i1 = v + n - j - 1
                segs[b, s + j, 0] = ring_xy[b, i0, 0]
                segs[b, s + j, 1] = ring_xy[b, i0, 1]
                segs[b, s + j, 2] = ring_xy[b, i1, 0]
                segs[b, s + j, 3] = ring_xy[b, i1, 1]
        s += n
        v += n


@njit(cache=True)
def _motion_f32(b, normal, delta, entry, g_rot, g_trans, curv, reset_gain, reset_turn, phys, virt,
                dt, double_cos):
    """The authors' pose update (``user_state::step``, ``src/user_state.cpp`` at 1978288) in
    float32, for one slot.

    Their heading is kept as they keep it (``fmod(θ, 2π)`` after a redirected or reset turn,
    negative values included, unwrapped otherwise; a freeze-turn's fixed ``reset_turn`` per reset
    frame is added in float32 too); a turning frame with rotation gain exactly 1
    is their "no redirection" unit, whose turn is not followed by the ``fmod`` (the bundled
    controllers' redirected turns never have gain 1). Gains arrive as float32 values.

    The step ``x_off = cos(θ)·dpos`` calls an unqualified ``cos`` of a float, which resolves
    differently in different builds of the same file: ``double_cos`` is C's double ``cos``, the
    product then taken in double and rounded once (their ARC build); otherwise ``cosf`` and a
    float product (their Vis-Poly build). Each matches its own trace step for step.
    """
    f32 = np.float32
    dx = f32(delta[b, 0])
    dy = f32(delta[b, 1])
    dpos = math.sqrt(dx * dx + dy * dy)
    dth = f32(delta[b, 2])
    th = f32(phys[b, 2])
    two_pi = TWO_PI_F32
    if normal:
        g = f32(g_rot[b])
        if dth != 0.0:
            th = th + dth * g
            if g != 1.0:
                th = fmod_f32(th, two_pi)
        if dpos != 0.0:
            dpos = dpos * f32(g_trans[b])
            if curv[b] != 0.0:
                th = th + f32(dt) * f32(curv[b])
        virt[b, 0] = entry[b, 0]
        virt[b, 1] = entry[b, 1]
        virt[b, 2] = fmod_f32(f32(entry[b, 2]), two_pi)
    else:
        th = fmod_f32(th + dth * f32(reset_gain[b]) + f32(reset_turn[b]), two_pi)
    if double_cos:
        td = np.float64(th)
        phys[b, 0] = f32(phys[b, 0]) + f32(math.cos(td) * np.float64(dpos))
        phys[b, 1] = f32(phys[b, 1]) + f32(math.sin(td) * np.float64(dpos))
    else:
        phys[b, 0] = f32(phys[b, 0]) + math.cos(th) * dpos
        phys[b, 1] = f32(phys[b, 1]) + math.sin(th) * dpos
    phys[b, 2] = th


@njit(cache=True)
def apply_motion(live, decide, delta, entry, g_rot, g_trans, curv, reset_gain, reset_turn, phys,
                 virt, old_phys, old_virt, dt, authors=None, authors_double_cos=True):
    """Pose update of every live slot (docs/model.md#gains).

    Normal mode: the virtual pose becomes the entry; the physical heading turns ``g_rot·dθ``
    (turning frames), then on walking frames the curvature rate turns it ``curv·dt`` before the
    step of ``g_trans·|Δp|`` along the new heading. Reset mode: the physical heading turns
    ``reset_gain·dθ + reset_turn`` (the freeze-turn's fixed turn per frame) and the virtual pose
    stays frozen (docs/model.md#reset-execution). With ``authors`` (``simulation.arithmetic:
    authors``) the same update in the authors' float32 (:func:`_motion_f32` with
    ``authors_double_cos``, docs/model.md#arithmetic); ``authors`` None or False: float64 (None
    compiles only that, as in :func:`prepare_frame`).
    """
    for b in range(live.shape[0]):
        if not live[b]:
            continue
        for i in range(3):
            old_phys[b, i] = phys[b, i]
            old_virt[b, i] = virt[b, i]
        if authors is not None and authors:  # pruned at compile time when None
            _motion_f32(b, decide[b], delta, entry, g_rot, g_trans, curv, reset_gain, reset_turn,
                        phys, virt, dt, authors_double_cos)
            continue
        dth = delta[b, 2]
        dpos = math.hypot(delta[b, 0], delta[b, 1])
        th = phys[b, 2]
        if decide[b]:
            if dth != 0.0:
                th += g_rot[b] * dth
            if dpos != 0.0:
                th += curv[b] * dt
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
ANSWER_ASK = 2  # only pymunk can tell (the fused loop then steps the space)
D_STATIC, D_MOVING, D_VIRTUAL_STATIC, D_VIRTUAL_MOVING = 0, 1, 2, 3  # columns of ``dist``


@njit(cache=True)
def moving_clearance(px, py, segs, ring_xy, ring_off, n_static_segs, n_static_rings, n_rings):
    """The centre's signed distance to the nearest moving polygon (moving ring k's edges follow
    the static ones in ring order): negative inside one, ``inf`` without any."""
    dm = np.inf
    e = n_static_segs
    for k in range(n_static_rings, n_rings):
        a = ring_off[k]
        n = ring_off[k + 1] - a
        d = clearance_range(px, py, segs, e, e + n)
        if point_in_ring(px, py, ring_xy, a, a + n):
            d = -d
        if d < dm:
            dm = d
        e += n
    return dm


@njit(cache=True)
def signed_clearances(px, py, segs, ring_xy, ring_off, n_static_segs, n_static_rings, n_rings):
    """The centre's signed distances ``(static, moving)`` (docs/model.md#contact-truth): to the
    static solid (walls and static obstacles) and to the nearest moving polygon
    (:func:`moving_clearance`), negative where the centre is inside it (beyond a wall, inside an
    obstacle or a moving polygon)."""
    ds = clearance_range(px, py, segs, 0, n_static_segs)
    if not is_legal(px, py, ring_xy, ring_off, n_static_rings):
        ds = -ds
    return ds, moving_clearance(px, py, segs, ring_xy, ring_off, n_static_segs, n_static_rings,
                                n_rings)


@njit(cache=True)
def measure(sel, xy, segs, ring_xy, ring_off, n_static_segs, n_static_rings, n_rings, use_index,
            ix, h, dist, col):
    """:func:`signed_clearances` of the slots with ``sel[b]`` at ``xy[b]`` into ``dist[b, col]``
    and ``dist[b, col + 1]``; with ``use_index`` the static part through the visibility index
    (a big world, docs/visindex.md#engine; the same distances; ``h`` its exact-arithmetic
    scratch). ``use_index`` is ``None`` (or ``False``) for the sweeps: ``None`` compiles only
    them (:class:`walker.geometry.visindex.EngineIndex`)."""
    for b in range(sel.shape[0]):
        if not sel[b]:
            continue
        px = xy[b, 0]
        py = xy[b, 1]
        if use_index is not None and use_index:  # pruned at compile time when None
            ds = index_clearance(px, py, ix, segs[b], n_static_segs)
            if not index_free(px, py, ix, h):
                ds = -ds
            dist[b, col] = ds
            dist[b, col + 1] = moving_clearance(px, py, segs[b], ring_xy[b], ring_off,
                                                n_static_segs, n_static_rings, n_rings)
        else:
            dist[b, col], dist[b, col + 1] = signed_clearances(
                px, py, segs[b], ring_xy[b], ring_off, n_static_segs, n_static_rings, n_rings)


@njit(cache=True, inline="always")
def _answer(s, radius, margin):
    if s < radius - margin:
        return ANSWER_YES
    if s > radius + margin:
        return ANSWER_NO
    return ANSWER_ASK


@njit(cache=True)
def classify(sel, dist, radius_m, buffer_m, margin_m, code, need):
    """What pymunk would answer (docs/model.md#fused-loop), for the slots with ``sel[b]``, from the
    signed distances ``dist``: a circle of radius R around the centre overlaps what lies at signed
    distance s when s < R; :data:`ANSWER_YES` where s < R − ``margin_m``, :data:`ANSWER_NO` where
    s > R + ``margin_m``, :data:`ANSWER_ASK` between (pymunk decides). ``need[0]`` / ``need[1]``
    are set when some physical / virtual answer is :data:`ANSWER_ASK`."""
    need[0] = False
    need[1] = False
    for b in range(sel.shape[0]):
        if not sel[b]:
            continue
        ps = dist[b, D_STATIC]
        pm = dist[b, D_MOVING]
        vs = min(dist[b, D_VIRTUAL_STATIC], dist[b, D_VIRTUAL_MOVING])
        code[b, C_BODY_STATIC] = _answer(ps, radius_m, margin_m)
        code[b, C_BODY_MOVING] = _answer(pm, radius_m, margin_m)
        code[b, C_BUFFER] = _answer(min(ps, pm), buffer_m, margin_m)
        code[b, C_VIRTUAL_BODY] = _answer(vs, radius_m, margin_m)
        code[b, C_VIRTUAL_BUFFER] = _answer(vs, buffer_m, margin_m)
        for i in range(C_VIRTUAL_BODY):
            if code[b, i] == ANSWER_ASK:
                need[0] = True
        for i in range(C_VIRTUAL_BODY, N_CONTACTS):
            if code[b, i] == ANSWER_ASK:
                need[1] = True


@njit(cache=True)
def resolve(sel, code, pymunk, contact):
    """The contacts of the slots with ``sel[b]``: the certain answers of ``code``, pymunk's
    (``pymunk``, written by the caller after stepping the space) where it said ASK."""
    for b in range(sel.shape[0]):
        if not sel[b]:
            continue
        for i in range(N_CONTACTS):
            c = code[b, i]
            contact[b, i] = pymunk[b, i] if c == ANSWER_ASK else c == ANSWER_YES


@njit(cache=True)
def nearest_solid(px, py, segs, seg_obj, n_segs, ring_xy, ring_off, n_static_segs, n_static_rings,
                  n_rings):
    """The nearest physical object to p, containment first: ``(object, segment, distance)``.

    A moving polygon whose inside holds p is the nearest (distance 0, its nearest edge): a body
    inside a moving obstacle wider than itself is farther than its radius from every edge, yet in
    contact (docs/model.md#contact-truth). Otherwise :func:`walker.geometry.nearest_object`."""
    e = n_static_segs
    for k in range(n_static_rings, n_rings):
        a = ring_off[k]
        n = ring_off[k + 1] - a
        if point_in_ring(px, py, ring_xy, a, a + n):
            best_s = e
            best_d = np.inf
            for i in range(e, e + n):
                d = point_segment_distance(px, py, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3])
                if d < best_d:
                    best_d = d
                    best_s = i
            return seg_obj[best_s], best_s, 0.0
        e += n
    return nearest_object(px, py, segs, seg_obj, n_segs)


@njit(cache=True)
def trigger_fires(x, y, heading, segs, seg_obj, obj_kind, n_segs, ring_xy, ring_off,
                  n_static_segs, n_static_rings, n_rings, corner_normal):
    """The reset trigger's rule once the buffer touches physical geometry (docs/model.md#facing):
    the nearest object (:func:`nearest_solid`) moves (a moving obstacle or another user), or the
    user heads into its nearest edge (heading·n < 0, n its facing normal)."""
    obj, s, _ = nearest_solid(x, y, segs, seg_obj, n_segs, ring_xy, ring_off, n_static_segs,
                              n_static_rings, n_rings)
    if obj < 0:
        return False
    if obj_kind[obj] >= _MOVING:  # a moving obstacle or another user
        return True
    nx, ny = facing_normal(x, y, segs[s, 0], segs[s, 1], segs[s, 2], segs[s, 3], corner_normal)
    return math.cos(heading) * nx + math.sin(heading) * ny < 0.0


@njit(cache=True)
def undo_frame(
    live, flag, cursor, q_pos, from_path, entry, prev, phys, virt, old_phys, old_virt, contact,
    dist, body, segs, ring_xy, ring_off, n_static_segs, n_solid_segs, n_solid_rings, frames,
    undone, vdist, pdist, stall, bad_out,
):
    """After the physics step, part one: undo or consume (docs/model.md#contact).

    * Undo (poses restored, entry kept, a reset flagged; ``bad_out[b]``). ``body`` (the default
      rules): a step at whose end the body circle overlaps a wall or a static obstacle
      (``contact[b, C_BODY_STATIC]``, pymunk's answer) or whose centre path crosses one of their
      edges; moving obstacles never undo a step, since undoing it cannot move the user out of
      their way. Otherwise the authors' check: the centre path crosses an edge or the centre ends
      at an illegal position (inside a wall or any obstacle, moving ones included: the first
      ``n_solid_segs`` edges and ``n_solid_rings`` rings). Other users' bodies, which come last,
      never undo a step.
    * Otherwise the entry is consumed, the distances walked grow, and ``stall[b]`` (resets since
      the user last advanced along the path, a watchdog) restarts.
    """
    for b in range(live.shape[0]):
        bad_out[b] = False
        if not live[b]:
            continue
        px = phys[b, 0]
        py = phys[b, 1]
        ox = old_phys[b, 0]
        oy = old_phys[b, 1]
        moved = px != ox or py != oy
        if body:
            bad = contact[b, C_BODY_STATIC]
            # the centre can have crossed an edge only if that edge is within the step's length
            n_cross = n_static_segs if moved and math.hypot(px - ox, py - oy) >= dist[
                b, D_STATIC] else 0
        else:
            bad = not is_legal(px, py, ring_xy[b], ring_off, n_solid_rings)
            n_cross = n_solid_segs if moved else 0
        if not bad:
            for i in range(n_cross):
                if segments_intersect(ox, oy, px, py, segs[b, i, 0], segs[b, i, 1],
                                      segs[b, i, 2], segs[b, i, 3]):
                    bad = True
                    break
        if bad:
            for i in range(3):
                phys[b, i] = old_phys[b, i]
                virt[b, i] = old_virt[b, i]
            flag[b] = True
            undone[b] += 1
            bad_out[b] = True
        else:
            if from_path[b]:
                cursor[b] += 1
                stall[b] = 0
                vdist[b] += math.hypot(entry[b, 0] - prev[b, 0], entry[b, 1] - prev[b, 1])
            else:
                q_pos[b] += 1
            pdist[b] += math.hypot(px - ox, py - oy)
            prev[b, 0] = entry[b, 0]
            prev[b, 1] = entry[b, 1]
            prev[b, 2] = entry[b, 2]
        frames[b] += 1


@njit(cache=True)
def affected_groups(live, bad, users, affected):
    """``affected[b]``: a slot of a trial (its ``users`` consecutive slots) in which some user's
    step was undone this frame; their end-of-frame state differs from the stepped one, so their
    contacts are asked again there. True if any slot is."""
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
def end_frame(
    live, mode, flag, post_dyn, q_pos, q_len, cursor, n_entries, phys, contact, dist,
    corner_normal, segs, seg_obj, obj_kind, ring_xy, ring_off, n_segs, n_static_segs,
    n_static_rings, n_rings, colliding, collisions, collision_frames, vcontacts, clear_out,
    reset_frames, start, done,
):
    """After the physics step, part two: contacts at the frame's end, the reset trigger
    (docs/model.md#contact-truth, docs/model.md#facing).

    * Contact: ``colliding[b]`` is whether the body overlaps any physical geometry (moving
      obstacles and other users included) at the end of the frame, pymunk's answer;
      ``collision_frames`` counts such frames and ``collisions`` the runs of them (contact
      events); ``vcontacts`` counts the frames whose body overlaps virtual geometry;
      ``clear_out[b]`` is the centre's distance to physical geometry (0 inside it).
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
    for b in range(live.shape[0]):
        start[b] = False
        done[b] = False
        if not live[b]:
            continue
        clear_out[b] = max(0.0, min(dist[b, D_STATIC], dist[b, D_MOVING]))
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
                trigger_fires(phys[b, 0], phys[b, 1], phys[b, 2], segs[b], seg_obj, obj_kind,
                              n_segs, ring_xy[b], ring_off, n_static_segs, n_static_rings,
                              n_rings, corner_normal):
            flag[b] = True
        if mode[b] == MODE_RESET:
            reset_frames[b] += 1
        done[b] = (not start[b] and q_pos[b] >= q_len[b] and cursor[b] >= n_entries[b])


@njit(cache=True)
def start_resets(
    slots, directions, phys, virt, queue, q_pos, q_len, mode, reset_timer, reset_gain,
    reset_turn, freeze, resets, reset_frames, n_turn_frames, turn_step, antiparallel_fix,
    post_dyn, post_dyn_frames, dyn_nearest, pause_v, pause_v_extra, pause_p, pause_p_extra,
    cool_p, stall, exact=False, prev=None, authors_turn_step=0.0,
):
    """Begin the resets of ``slots`` toward ``directions`` (len, 2) (docs/model.md#reset-execution).

    The virtual world turns 360° at the turn speed (``n_turn_frames`` entries plus the final one
    that the controller redirects), in the same direction as the physical turn, which goes the long
    way round to the target (``c = −sign(a)·(2π − |a|)``) with gain ``|c|/2π``. With
    ``antiparallel_fix`` a target exactly behind the user (signed angle 0 by the authors'
    convention) is treated as |a| = π instead of leaving the user facing the wall
    (docs/differences.md#antiparallel). Moving obstacles pause (virtual: the frozen window;
    physical: longer, docs/model.md#moving-pause); a physical one that has just stood still for its
    longest run walks on first (``cool_p``, see :func:`advance_moving`).

    With ``exact`` (docs/model.md#exact-turn) the last queued entry is played in reset mode too
    (one more reset frame), so the controller redirects none of the turn and the physical turn
    ends exactly at the target.

    With ``freeze`` (the freeze-turn, docs/model.md#freeze) the virtual world holds still instead:
    the user turns physically the short way to the target at the turn speed (``reset_turn`` per
    reset frame, in ``ceil(|a|/δ)`` frames), and every queued entry is the frozen virtual pose.

    With ``prev`` (the last consumed entries) and ``authors_turn_step`` (float32 ``angle_per_dt``)
    the turn is computed as the authors' ``resetter::reorient_to_target`` does, in float32
    (``simulation.arithmetic: authors``, docs/model.md#arithmetic): the angle to
    ``normalize((p + d) − p)``, the complement and the gain in float32, and the queued headings
    accumulated from ``fmod(θ_entry, 2π)`` with ``clamp_rotation`` in float32. The freeze-turn,
    not the authors', stays in float64.
    """
    for i in range(slots.shape[0]):
        b = slots[i]
        dx = directions[i, 0]
        dy = directions[i, 1]
        if freeze:
            hx = math.cos(phys[b, 2])
            hy = math.sin(phys[b, 2])
            a = signed_angle(hx, hy, dx, dy)
            if antiparallel_fix and a == 0.0 and hx * dx + hy * dy < 0.0:
                a = math.pi
            n = max(1, int(math.ceil(abs(a) / turn_step - 1e-12)))
            reset_gain[b] = 0.0
            reset_turn[b] = a / n
            for j in range(n + 1):
                queue[b, j, 2] = virt[b, 2]
        elif prev is not None:
            n = n_turn_frames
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
            if antiparallel_fix and a32 == 0.0 and hx * tx + hy * ty < 0.0:
                a32 = np.float32(math.pi)
            sa = 1.0 if a32 > 0.0 else (-1.0 if a32 < 0.0 else 0.0)
            c32 = (TWO_PI_F32 - abs(a32)) * np.float32(-sa)
            reset_gain[b] = abs(c32) / TWO_PI_F32
            sc = 1.0 if c32 > 0.0 else (-1.0 if c32 < 0.0 else 0.0)
            step32 = np.float32(authors_turn_step) * np.float32(sc) * np.float32(-1.0)
            h32 = fmod_f32(np.float32(prev[b, 2]), TWO_PI_F32)
            queue[b, n, 2] = h32
            for k in range(1, n + 1):
                h32 = clamp_rotation_f32(h32 + step32, TWO_PI_F32)
                queue[b, n - k, 2] = h32
        else:
            n = n_turn_frames
            reset_turn[b] = 0.0
            hx = math.cos(phys[b, 2])
            hy = math.sin(phys[b, 2])
            a = signed_angle(hx, hy, dx, dy)
            if antiparallel_fix and a == 0.0 and hx * dx + hy * dy < 0.0:
                a = math.pi
            sa = 1.0 if a > 0.0 else (-1.0 if a < 0.0 else 0.0)
            c = -sa * (2.0 * math.pi - abs(a))
            reset_gain[b] = abs(c) / (2.0 * math.pi)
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
        q_pos[b] = 0
        q_len[b] = n + 1
        mode[b] = MODE_RESET
        reset_timer[b] = n + 1 if exact and not freeze else n
        resets[b] += 1
        stall[b] += 1
        reset_frames[b] += 1  # the start frame already counts as resetting (docs/model.md#reset-execution)
        if dyn_nearest[i]:
            post_dyn[b] = post_dyn_frames
        for k in range(pause_v.shape[1]):
            pause_v[b, k] = n + pause_v_extra
        for k in range(pause_p.shape[1]):
            if cool_p[b, k] == 0:
                pause_p[b, k] = n + pause_p_extra


# columns of the per-slot metric accumulator (record_metrics; walker.simulation.sim reads them)
M_TRANS_M, M_ROT_RAD, M_CURV_RAD = 0, 1, 2  # injected translation / rotation by gain / curvature
M_N_WALK, M_SUM_GT, M_MIN_GT, M_MAX_GT = 3, 4, 5, 6
M_N_TURN, M_SUM_GR, M_MIN_GR, M_MAX_GR = 7, 8, 9, 10
M_SUM_CURV, M_MIN_CURV, M_MAX_CURV = 11, 12, 13  # |rate|, and the signed extremes (rad/s)
M_SUM_CLEAR, M_SUM_CENTRE, M_MAX_CENTRE = 14, 15, 16
METRIC_SLOTS = 17


@njit(cache=True)
def record_metrics(live, decide, accepted, delta, g_rot, g_trans, curv, phys, clear, cx, cy, dt,
                   acc):
    """Accumulate each live slot's per-trial metrics after the frame (docs/model.md#metrics).

    On a redirected (normal-mode) frame whose step was accepted: the injected translation
    ``|g_t − 1|·|Δp|`` and the gain's statistics on walking frames, the rotation from the rotation
    gain ``|g_r − 1|·|dθ|`` on turning frames, the rotation from curvature ``|rate|·dt`` on
    walking frames. Every frame: the distance to the nearest physical geometry and to the room's
    centre (``cx``, ``cy``; its sum and its largest value). Resets are not redirection and are left out.
    """
    for b in range(live.shape[0]):
        if not live[b]:
            continue
        acc[b, M_SUM_CLEAR] += clear[b]
        centre = math.hypot(phys[b, 0] - cx, phys[b, 1] - cy)
        acc[b, M_SUM_CENTRE] += centre
        acc[b, M_MAX_CENTRE] = max(acc[b, M_MAX_CENTRE], centre)
        if not decide[b] or not accepted[b]:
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
            k = curv[b]
            acc[b, M_TRANS_M] += abs(g - 1.0) * dpos
            acc[b, M_CURV_RAD] += abs(k) * dt
            acc[b, M_N_WALK] += 1.0
            acc[b, M_SUM_GT] += g
            acc[b, M_MIN_GT] = min(acc[b, M_MIN_GT], g)
            acc[b, M_MAX_GT] = max(acc[b, M_MAX_GT], g)
            acc[b, M_SUM_CURV] += abs(k)
            acc[b, M_MIN_CURV] = min(acc[b, M_MIN_CURV], k)
            acc[b, M_MAX_CURV] = max(acc[b, M_MAX_CURV], k)


@njit(cache=True)
def hold_path_synced(back, cursor, sync, track_len, tracks, centres):
    """Put the path-synchronised (SYNC_PATH) obstacles of the slots with ``back[b]`` (an undone
    step) where their tracks say after the consumed entries; True if there are any such obstacles
    (their polygons then need :func:`place_moving` for those slots; docs/model.md#orca)."""
    any_synced = False
    for k in range(sync.shape[0]):
        if sync[k] == SYNC_PATH:
            any_synced = True
    if not any_synced:
        return False
    for b in range(back.shape[0]):
        if not back[b]:
            continue
        for k in range(sync.shape[0]):
            if sync[k] != SYNC_PATH:
                continue
            c = min(cursor[b], track_len[b, k] - 1)
            centres[b, k, 0] = tracks[b, k, c, 0]
            centres[b, k, 1] = tracks[b, k, c, 1]
    return True
