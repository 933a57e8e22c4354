"""The fused frame loop: many frames per call into compiled code (docs/model.md#fused-loop).

:meth:`walker.simulation.sim.BatchSimulation.step` runs one frame as a sequence of compiled kernel
calls from Python and asks pymunk every contact. :func:`run_frames` runs the same kernels of
:mod:`walker.simulation.frame`, in the same order and on the same arrays, for as many frames as it
can without Python: until a reset starts or a trial ends (the reset policy and the results are
Python's), or until a frame whose contacts only pymunk can decide. The controller is called
through :func:`walker.observation.compiled_decide` on the state its ``compiled_state`` built.

pymunk (:mod:`walker.simulation.physics`) gives five answers per frame and slot
(:data:`walker.simulation.frame.CONTACT_NAMES`): does a circle of radius R (the body, or the body
plus the reset buffer) around the user's centre overlap the geometry of one space. The geometry
is solid (pymunk's static pieces and moving polygons), so the answer is whether the centre's
signed distance s to it (negative inside: :func:`walker.simulation.frame.signed_clearances`) is
below R. Where s < R − ``margin_m`` pymunk's answer is certainly yes, where s > R + ``margin_m``
certainly no (the margin, 1 µm, covers the rounding of both computations and of pymunk's
positions by orders of magnitude: ``walker.defaults.CONTACT_MARGIN_M``); only in between must the
space be stepped (:func:`walker.simulation.frame.classify`). For such a frame :func:`run_frames`
returns :data:`NEED_PHYSICS` with ``need`` set for the physical and the virtual space and
``phase`` saying which state to ask about: 1, the frame's step (the caller steps the spaces as
``step`` does); 2, the frame's end after an undone step (the caller puts the bodies there). The
caller writes pymunk's answers into ``pymunk`` and calls again with ``resume`` = ``phase``; the
loop takes them where it could not tell. A space that is not stepped keeps no state from one
step to the next (its kinematic bodies are put at their poses anew in every step, and no contact
outlives its step), so skipping it changes nothing. The results are the same as ``step``'s,
frame for frame (tests/test_fused.py, tests/test_contacts.py).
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

from walker.geometry.visindex import IndexArrays
from walker.observation import compiled_decide
from walker.simulation.frame import (
    D_STATIC,
    D_VIRTUAL_STATIC,
    advance_moving,
    affected_groups,
    apply_motion,
    classify,
    end_frame,
    hold_path_synced,
    measure,
    place_moving,
    place_users,
    prepare_frame,
    record_metrics,
    resolve,
    undo_frame,
)

__all__ = ["SlotArrays", "MovingArrays", "FrameConstants", "run_frames", "NEED_PHYSICS",
           "EVENT", "LIMIT"]

NEED_PHYSICS = 0
"""The current frame's contacts need pymunk: ask the spaces of ``need`` about the state of
``phase``, write the answers into ``pymunk``, then resume with ``resume=phase``."""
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
    code: np.ndarray
    """(B, N_CONTACTS) int64: what pymunk would answer (yes, no, ask) at the state classified."""
    contact: np.ndarray
    """(B, N_CONTACTS) bool: the frame's contacts (``walker.simulation.frame.CONTACT_NAMES``)."""
    pymunk: np.ndarray
    """(B, N_CONTACTS) bool: pymunk's answers, written by the caller after :data:`NEED_PHYSICS`."""
    dist: np.ndarray
    """(B, 4) float64: the centre's signed distances (``walker.simulation.frame.D_*`` columns)."""
    bad: np.ndarray
    """(B,) bool: the slot's step was undone this frame."""
    affected: np.ndarray
    """(B,) bool: a slot of a trial with an undone step this frame (its end state is asked)."""
    accepted: np.ndarray
    need: np.ndarray
    """(2,) bool, set with :data:`NEED_PHYSICS`: step the physical / the virtual space."""
    phase: np.ndarray
    """(1,) int64, set with :data:`NEED_PHYSICS`: 1, ask about the frame's step; 2, about its
    end state (where undone steps put the users back)."""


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
    released: np.ndarray
    """(B,) pauses cut short by the bound (docs/model.md#moving-pause), counted per trial."""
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
    authors: bool | None
    """True: ``simulation.arithmetic: authors`` (docs/model.md#arithmetic); None: float64 (the
    float32 branches are then not compiled, :func:`walker.simulation.frame.prepare_frame`)."""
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
    n_static_rings: int
    solid_segs: int
    solid_rings: int
    margin_m: float
    """Where a signed distance is within this of a radius, pymunk decides the contact."""
    v_ring_off: np.ndarray
    v_n_static_segs: int
    v_n_static_rings: int
    v_n_rings: int
    v_h: np.ndarray
    """(16,) float64 scratch of the index's exact point location."""
    v_index: bool | None
    """True: find the virtual clearance through the visibility index (a big virtual world:
    docs/visindex.md#engine); None: the sweeps (the index's kernels are then not compiled,
    :class:`walker.geometry.visindex.EngineIndex`)."""
    v_ix: IndexArrays
    """The virtual environment's index (a placeholder unless ``v_index``)."""


@njit(cache=True, inline="always")
def _move(s, m, tracks, c):
    advance_moving(s.live, s.from_path, s.cursor, tracks, m.track_len, m.sync, m.loop, m.idx,
                   m.pause, m.still, m.cool, c.max_still, c.walk_after, m.centres, m.old_centres,
                   m.released)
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
def _classify(s, sel, pm, vm, c):
    """Measure and classify the contacts of the slots with ``sel``; True if pymunk must tell."""
    measure(sel, s.phys, pm.segs, pm.ring_xy, c.ring_off, c.n_static_segs, c.n_static_rings,
            c.n_rings, None, c.v_ix, c.v_h, s.dist, D_STATIC)
    measure(sel, s.virt, vm.segs, vm.ring_xy, c.v_ring_off, c.v_n_static_segs,
            c.v_n_static_rings, c.v_n_rings, c.v_index, c.v_ix, c.v_h, s.dist, D_VIRTUAL_STATIC)
    classify(sel, s.dist, c.radius_m, c.trigger_m, c.margin_m, s.code, s.need)
    return s.need[0] or s.need[1]


@njit(cache=True, inline="always")
def _undo(s, pm, vm, v_tracks, c):
    """A frame after its contacts: undo or consume, then the users and obstacles an undo put
    back; True if some slot's end state must be asked anew (:func:`affected_groups`)."""
    undo_frame(s.live, s.flag, s.cursor, s.q_pos, s.from_path, s.entry, s.prev, s.phys, s.virt,
               s.old_phys, s.old_virt, s.contact, s.dist, c.body, pm.segs, pm.ring_xy,
               c.ring_off, c.n_static_segs, c.solid_segs, c.solid_rings, s.frames, s.undone,
               s.vdist, s.pdist, s.stall, s.bad)
    if c.users > 1:
        _place_others(s, pm, c, False)
    if not affected_groups(s.live, s.bad, c.users, s.affected):
        return False
    if vm.k and hold_path_synced(s.bad, s.cursor, vm.sync, vm.track_len, v_tracks, vm.centres):
        place_moving(s.bad, vm.centres, vm.radii, vm.sides, vm.segs, vm.ring_xy,
                     vm.n_static_segs, vm.ring_static)
    return True


@njit(cache=True, inline="always")
def _finish(s, pm, c):
    """The frame's end: contacts counted, the trigger, metrics; True on an event."""
    n = s.live.shape[0]
    end_frame(s.live, s.mode, s.flag, s.post_dyn, s.q_pos, s.q_len, s.cursor, s.n_entries,
              s.phys, s.contact, s.dist, c.corner_normal, pm.segs, c.seg_obj, c.obj_kind,
              pm.ring_xy, c.ring_off, c.n_segs, c.n_static_segs, c.n_static_rings, c.n_rings,
              s.colliding, s.collisions, s.collision_frames, s.vcontacts, s.clear_now,
              s.reset_frames, s.start, s.done)
    for b in range(n):
        s.accepted[b] = not s.bad[b]
    record_metrics(s.live, s.decide, s.accepted, s.delta, s.g_rot, s.g_trans, s.g_curv, s.phys,
                   s.clear_now, c.cx, c.cy, c.dt, s.acc)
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

        ``code`` is :data:`NEED_PHYSICS` (a frame waits for pymunk's answers, ``phase`` says
        which; call again with ``resume`` = ``phase`` once ``pymunk`` holds them), :data:`EVENT`
        (the last finished frame starts a reset or ends a trial) or :data:`LIMIT`. ``resume`` 0
        starts a new frame.
        """
        n = len(stamp) * 0  # the sources' digest is part of the cache key (_sources_stamp)
        # borrowed views: the caller keeps the arrays alive for the call, and numba's atomic
        # reference counting of them, at every call and tuple access, cost ~60 % of a frame
        cstate, s, entries, pm, p_tracks, vm, v_tracks, c = _borrowed(
            (cstate, s, entries, pm, p_tracks, vm, v_tracks, c))
        phase = resume
        while True:
            if phase == 0:
                if n >= max_frames:
                    return LIMIT, n
                _begin(cstate, s, entries, pm, p_tracks, vm, v_tracks, c)
                if _classify(s, s.live, pm, vm, c):
                    s.phase[0] = 1
                    return NEED_PHYSICS, n
                phase = 1
            if phase == 1:
                resolve(s.live, s.code, s.pymunk, s.contact)
                if _undo(s, pm, vm, v_tracks, c) and _classify(s, s.affected, pm, vm, c):
                    s.phase[0] = 2
                    return NEED_PHYSICS, n
                phase = 2
            resolve(s.affected, s.code, s.pymunk, s.contact)
            for b in range(s.live.shape[0]):
                s.affected[b] = False
            n += 1
            if _finish(s, pm, c):
                return EVENT, n
            phase = 0

    return run_frames


run_frames = _compile_run_frames(_sources_stamp())
