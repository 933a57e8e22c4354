"""The fused frame loop: many frames per call into compiled code (docs/model.md#fused-loop).

:meth:`walker.simulation.sim.BatchSimulation.step` runs one frame as a sequence of compiled kernel
calls from Python. :func:`run_frames` runs the same kernels of :mod:`walker.simulation.frame`, in
the same order and on the same arrays, for as many frames as it can without Python: until a reset
starts or a trial ends (the reset policy and the results are Python's), or until a frame whose
contacts pymunk has to decide. The controller is called through
:func:`walker.observation.compiled_decide` on the state its ``compiled_state`` built.

pymunk (:mod:`walker.simulation.physics`) answers two questions per frame and slot:

* Does the reset buffer touch physical geometry? :func:`walker.simulation.frame.finish_frame`
  reads that answer only when the trigger is armed and the trigger's own geometric test passes
  at the new pose (``touch and trigger_armed(...) and would_trigger(...)``, both pure functions of
  the state before the step). A frame needs the physical space only if some slot is in that case.
* Does the body overlap virtual geometry (a virtual contact frame)? Only if the body's centre is
  nearer than its radius to a virtual edge; a frame needs the virtual space if some slot's centre
  is within radius + ``margin_m`` of one.

For such a frame :func:`run_frames` stops after the pose update and returns
:data:`NEED_PHYSICS` with ``need_p`` / ``need_v`` set; the caller steps the needed spaces exactly
as ``step`` does, writes their contacts into ``touch`` / ``overlap`` and calls again with
``resume=True`` to finish the frame. In every other frame the contacts that matter are false, as
pymunk would report them, and pymunk is not stepped: its kinematic bodies are put at their old
poses with the frame's velocity anew in every step, and with a collision persistence of one step no
contact outlives the step it was found in, so the steps that run see exactly what they would have
seen. The results are the same as ``step``'s, frame for frame (tests/test_fused.py).
"""

from __future__ import annotations

import hashlib
import importlib.util
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from walker.geometry import clearance_range
from walker.geometry.visindex import IndexArrays, index_clearance
from walker.observation import compiled_decide
from walker.simulation.frame import (
    advance_moving,
    apply_motion,
    finish_frame,
    hold_path_synced,
    place_moving,
    place_users,
    prepare_frame,
    record_metrics,
    trigger_armed,
    would_trigger,
)

__all__ = ["SlotArrays", "MovingArrays", "FrameConstants", "run_frames", "NEED_PHYSICS",
           "EVENT", "LIMIT"]

NEED_PHYSICS = 0
"""The current frame's contacts need pymunk: step the spaces of ``need_p`` / ``need_v``, then
resume."""
EVENT = 1
"""A frame finished in which a reset starts or a trial ends."""
LIMIT = 2
"""``max_frames`` frames finished without either."""


class SlotArrays(NamedTuple):
    """The per-slot arrays of :class:`walker.simulation.sim.BatchSimulation` (same names)."""

    live: np.ndarray
    mode: np.ndarray
    reset_timer: np.ndarray
    post_dyn: np.ndarray
    cursor: np.ndarray
    n_entries: np.ndarray
    queue: np.ndarray
    q_pos: np.ndarray
    q_len: np.ndarray
    prev: np.ndarray
    entry: np.ndarray
    delta: np.ndarray
    decide: np.ndarray
    from_path: np.ndarray
    first: np.ndarray
    reset_gain: np.ndarray
    reset_turn: np.ndarray
    phys: np.ndarray
    virt: np.ndarray
    old_phys: np.ndarray
    old_virt: np.ndarray
    flag: np.ndarray
    start: np.ndarray
    done: np.ndarray
    frames: np.ndarray
    reset_frames: np.ndarray
    undone: np.ndarray
    vdist: np.ndarray
    pdist: np.ndarray
    stall: np.ndarray
    colliding: np.ndarray
    collisions: np.ndarray
    collision_frames: np.ndarray
    clear_now: np.ndarray
    acc: np.ndarray
    vcontacts: np.ndarray
    others: np.ndarray
    others_pose: np.ndarray
    others_present: np.ndarray
    g_rot: np.ndarray
    g_trans: np.ndarray
    g_curv: np.ndarray
    touch: np.ndarray
    """(B,) the physical buffer's contacts of the frame being finished (written by the caller)."""
    overlap: np.ndarray
    """(B,) the virtual body's contacts of the frame being finished (written by the caller)."""
    need_p: np.ndarray
    """(B,) set with :data:`NEED_PHYSICS`: slots whose buffer contact decides the trigger."""
    need_v: np.ndarray
    """(B,) set with :data:`NEED_PHYSICS`: slots whose body may overlap virtual geometry."""
    undone_before: np.ndarray
    accepted: np.ndarray


class MovingArrays(NamedTuple):
    """One environment's moving-obstacle arrays (``walker.simulation.sim._Moving``), tracks apart
    (they grow when a longer trial is loaded)."""

    k: int
    sync: np.ndarray
    loop: np.ndarray
    track_len: np.ndarray
    idx: np.ndarray
    pause: np.ndarray
    still: np.ndarray
    cool: np.ndarray
    centres: np.ndarray
    old_centres: np.ndarray
    radii: np.ndarray
    sides: np.ndarray
    segs: np.ndarray
    ring_xy: np.ndarray
    n_static_segs: int
    ring_static: int
    """Ring vertices of the static geometry (where the moving polygons' vertices start)."""


class FrameConstants(NamedTuple):
    """Rules, user and physical-environment constants of a simulation."""

    dt: float
    authors: bool
    """``simulation.arithmetic: authors`` (docs/model.md#arithmetic)."""
    authors_double_cos: bool
    max_still: int
    walk_after: int
    body: bool
    corner_normal: bool
    radius_m: float
    trigger_m: float
    cx: float
    cy: float
    park_x: float
    park_y: float
    first_body: int
    users: int
    seg_obj: np.ndarray
    obj_kind: np.ndarray
    ring_off: np.ndarray
    n_segs: int
    n_rings: int
    n_static_segs: int
    solid_segs: int
    solid_rings: int
    v_n_segs: int
    """Virtual edges pymunk's virtual space holds (moving obstacles included)."""
    v_contact_m: float
    """Centre distance below which the body may overlap virtual geometry: radius + margin."""
    v_index: bool
    """Find the virtual clearance through the visibility index (a big virtual world:
    docs/visindex.md#engine)."""
    v_ix: IndexArrays
    """The virtual environment's index (a placeholder unless ``v_index``)."""


@njit(cache=True, inline="always")
def _move(s, m, tracks, c):
    advance_moving(s.live, s.from_path, s.cursor, tracks, m.track_len, m.sync, m.loop, m.idx,
                   m.pause, m.still, m.cool, c.max_still, c.walk_after, m.centres, m.old_centres)
    place_moving(s.live, m.centres, m.radii, m.sides, m.segs, m.ring_xy, m.n_static_segs,
                 m.ring_static)


@njit(cache=True, inline="always")
def _place_others(s, pm, c, set_old):
    """``BatchSimulation._place_users``: the other users' bodies where those users are now."""
    place_users(s.live, s.phys, s.others, s.live, c.park_x, c.park_y, pm.centres,
                pm.old_centres, c.first_body, set_old)
    place_moving(s.live, pm.centres, pm.radii, pm.sides, pm.segs, pm.ring_xy, pm.n_static_segs,
                 pm.ring_static)
    for b in range(s.others.shape[0]):
        for j in range(s.others.shape[1]):
            o = s.others[b, j]
            s.others_pose[b, j, 0] = s.phys[o, 0]
            s.others_pose[b, j, 1] = s.phys[o, 1]
            s.others_pose[b, j, 2] = s.phys[o, 2]
            s.others_present[b, j] = s.live[o]


@njit(cache=True, inline="always")
def _begin(cstate, s, entries, pm, p_tracks, vm, v_tracks, c):
    """A frame up to the pymunk step: entries, moving obstacles, the controller, the poses."""
    for b in range(s.live.shape[0]):
        s.first[b] = s.frames[b] == 0
    prepare_frame(s.live, s.mode, s.reset_timer, s.post_dyn, s.cursor, s.n_entries, entries,
                  s.q_pos, s.q_len, s.queue, s.prev, s.entry, s.delta, s.decide, s.from_path,
                  c.authors)
    if pm.k:
        _move(s, pm, p_tracks, c)
    if vm.k:
        _move(s, vm, v_tracks, c)
    compiled_decide(cstate)
    apply_motion(s.live, s.decide, s.delta, s.entry, s.g_rot, s.g_trans, s.g_curv, s.reset_gain,
                 s.reset_turn, s.phys, s.virt, s.old_phys, s.old_virt, c.dt, c.authors,
                 c.authors_double_cos)
    if c.users > 1:
        _place_others(s, pm, c, True)


@njit(cache=True, inline="always")
def _needs_physics(s, pm, vm, c):
    """Set ``need_p`` / ``need_v`` for the frame just begun (see the module's docstring)."""
    need = False
    for b in range(s.live.shape[0]):
        s.need_p[b] = False
        s.need_v[b] = False
        if not s.live[b]:
            continue
        if trigger_armed(s.mode[b], s.post_dyn[b], s.flag[b]) and would_trigger(
                s.phys[b, 0], s.phys[b, 1], s.phys[b, 2], pm.segs[b], c.seg_obj, c.obj_kind,
                c.n_segs, c.trigger_m, c.corner_normal):
            s.need_p[b] = True
            need = True
        if c.v_index:  # a big virtual world: the nearest edge through the index's grid
            near = index_clearance(s.virt[b, 0], s.virt[b, 1], c.v_ix, vm.segs[b], c.v_n_segs)
        else:
            near = clearance_range(s.virt[b, 0], s.virt[b, 1], vm.segs[b], 0, c.v_n_segs)
        if near < c.v_contact_m:
            s.need_v[b] = True
            need = True
    return need


@njit(cache=True, inline="always")
def _finish(s, pm, vm, v_tracks, c):
    """A frame after the pymunk step (``touch`` / ``overlap`` hold its contacts)."""
    n = s.live.shape[0]
    for b in range(n):
        if s.overlap[b] and s.live[b]:
            s.vcontacts[b] += 1
        s.undone_before[b] = s.undone[b]
    finish_frame(s.live, s.mode, s.flag, s.post_dyn, s.cursor, s.n_entries, s.q_pos, s.q_len,
                 s.from_path, s.entry, s.prev, s.phys, s.virt, s.old_phys, s.old_virt, s.touch,
                 c.body, c.corner_normal, c.radius_m, pm.segs, c.seg_obj, c.obj_kind, pm.ring_xy,
                 c.ring_off, c.n_segs, c.n_rings, c.n_static_segs, c.solid_segs, c.solid_rings,
                 c.trigger_m, s.frames, s.reset_frames, s.undone, s.vdist, s.pdist, s.stall,
                 s.colliding, s.collisions, s.collision_frames, s.clear_now, s.start, s.done)
    back = False
    for b in range(n):
        s.accepted[b] = s.undone[b] == s.undone_before[b]
        back = back or not s.accepted[b]
    record_metrics(s.live, s.decide, s.accepted, s.delta, s.g_rot, s.g_trans, s.g_curv, s.phys,
                   s.clear_now, c.cx, c.cy, c.dt, s.acc)
    if c.users > 1:
        _place_others(s, pm, c, False)
    if vm.k and back:
        for b in range(n):
            s.need_v[b] = not s.accepted[b]  # scratch: the slots put back
        if hold_path_synced(s.need_v, s.cursor, vm.sync, vm.track_len, v_tracks, vm.centres):
            place_moving(s.need_v, vm.centres, vm.radii, vm.sides, vm.segs, vm.ring_xy,
                         vm.n_static_segs, vm.ring_static)
    for b in range(n):
        if s.start[b] or (s.done[b] and s.live[b]):
            return True
    return False


@intrinsic
def _borrowed(typingctx, value):
    """``value`` with every array in it (through nested tuples) marked as not owned: their
    meminfo pointers set to NULL, so numba's reference counting skips them."""

    def codegen(context, builder, sig, args):
        def strip(ty, val):
            if isinstance(ty, types.Array):
                ary = context.make_array(ty)(context, builder, value=val)
                ary.meminfo = cgutils.get_null_value(ary.meminfo.type)
                ary.parent = cgutils.get_null_value(ary.parent.type)
                return ary._getvalue()
            if isinstance(ty, types.BaseTuple):
                out = val
                for i, t in enumerate(ty.types):
                    out = builder.insert_value(out, strip(t, builder.extract_value(val, i)), i)
                return out
            context.nrt.incref(builder, ty, val)  # returned: a new reference
            return val

        return strip(sig.args[0], args[0])

    return value(value), codegen


def _sources_stamp() -> str:
    """A digest of the sources compiled into :func:`run_frames`: this module, the frame kernels,
    the observation, the geometry kernels and the bundled controllers.

    numba's cache of a function is keyed on its own file (and its closure), not on the functions
    it calls, whose compiled code it contains; without this digest in the closure an edited
    controller kernel would keep running its old code in the fused loop. Controllers from other
    packages are not covered: clear ``__pycache__`` after editing one (or set
    ``NUMBA_CACHE_DIR``)."""
    h = hashlib.sha256()
    here = Path(__file__).resolve().parent
    files = [here / "fused.py", here / "frame.py", here.parent / "observation.py"]
    spec = importlib.util.find_spec("walker.controllers")  # its location, without importing it
    dirs = [here.parent / "geometry", *(Path(d) for d in (spec.submodule_search_locations or ()))]
    for d in dirs:
        files += sorted(d.glob("*.py"))
    for f in files:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _compile_run_frames(stamp: str):
    @njit(cache=True)
    def run_frames(cstate, s, entries, pm, p_tracks, vm, v_tracks, c, resume, max_frames):
        """Run frames of every live slot until an event: ``(code, frames finished)``.

        ``code`` is :data:`NEED_PHYSICS` (a frame is begun and waits for its contacts; call
        again with ``resume=True`` once ``touch`` / ``overlap`` hold them), :data:`EVENT` (the
        last finished frame starts a reset or ends a trial) or :data:`LIMIT`.
        """
        n = len(stamp) * 0  # the sources' digest is part of the cache key (_sources_stamp)
        # borrowed views: the caller keeps the arrays alive for the call, and numba's atomic
        # reference counting of them, at every call and tuple access, cost ~60 % of a frame
        cstate, s, entries, pm, p_tracks, vm, v_tracks, c = _borrowed(
            (cstate, s, entries, pm, p_tracks, vm, v_tracks, c))
        if resume:
            n += 1
            if _finish(s, pm, vm, v_tracks, c):
                return EVENT, n
        while n < max_frames:
            _begin(cstate, s, entries, pm, p_tracks, vm, v_tracks, c)
            if _needs_physics(s, pm, vm, c):
                return NEED_PHYSICS, n
            for b in range(s.live.shape[0]):
                s.touch[b] = False
                s.overlap[b] = False
            n += 1
            if _finish(s, pm, vm, v_tracks, c):
                return EVENT, n
        return LIMIT, n

    return run_frames


run_frames = _compile_run_frames(_sources_stamp())
