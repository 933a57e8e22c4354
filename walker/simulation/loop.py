"""The frame loop: one frame's sequence, written once (docs/model.md#frame-loop).

:func:`run_frames` runs frames of every live slot of a batch in compiled code, the kernels of
:mod:`walker.simulation.frame` in their order, for as many frames as it can; it pauses where
Python must answer and resumes where it paused:

* :data:`NEED_GAINS`: the gains come from outside (``cstate`` None: a controller without a
  compiled decision, or a driver's gains, docs/drivers.md); the caller writes them into
  ``s.g_rot``, ``s.g_trans``, ``s.g_curv`` and resumes with :data:`PHASE_MOVE`. With a
  controller's compiled state the loop calls :func:`walker.observation.compiled_decide` instead.
* :data:`NEED_PHYSICS`: a contact only pymunk can tell. pymunk
  (:mod:`walker.simulation.physics`) gives five answers per frame and slot
  (:data:`walker.simulation.frame.CONTACT_NAMES`): does a circle of radius R (the body, or the
  body plus the reset buffer) around the user's centre overlap the geometry of one space. The
  geometry is solid, so the answer is whether the centre's signed distance d to it (negative
  inside) is below R. Where d < R − ``margin_m`` pymunk's answer is certainly yes, where
  d > R + ``margin_m`` certainly no (1 µm, ``walker.defaults.CONTACT_MARGIN_M``, covers the
  rounding of both computations by orders of magnitude); only in between must the space be
  stepped (:func:`walker.simulation.frame.classify`). ``s.need`` says which spaces, ``s.phase``
  which state: :data:`PHASE_STEPPED`, the frame's step (the caller steps the spaces);
  :data:`PHASE_END`, the frame's end after an undone step (the caller puts the bodies there).
  The caller writes pymunk's answers into ``s.pymunk`` and resumes with ``s.phase``. With
  ``reference`` every contact is asked (the reference the classification is tested against:
  :meth:`walker.simulation.sim.BatchSimulation.step`). A space that is not stepped keeps no state
  from one step to the next (its kinematic bodies are put at their poses anew in every step, and
  no contact outlives its step), so skipping it changes nothing.
* :data:`EVENT`: a frame finished in which a reset starts or a trial ends (the reset policy and
  the results are Python's); :data:`LIMIT`: ``max_frames`` frames finished.

One frame at a time (``max_frames=1``) and many frames per call are the same code; the results
are the same frame for frame (tests/test_fused.py, tests/test_contacts.py)::

    sim.py   BatchSimulation._run ── run_frames(cstate, s, pm, vm, c, resume, max_frames, reference)
                 │  NEED_GAINS    → driver / controller.decide → s.g_*      (resume PHASE_MOVE)
                 │  NEED_PHYSICS  → BatchSpace.step / place → s.pymunk     (resume s.phase)
                 │  EVENT         → policy.directions, start_resets, results
    loop.py  _begin ─ decide ─ _move ─ _classify ─ resolve ─ _undo ─ (_classify) ─ resolve ─ _finish
    frame.py prepare_frame, advance_moving, place_moving, apply_motion, place_users, measure,
             classify, resolve, undo_frame, affected_groups, hold_path_synced, end_frame,
             record_metrics
"""

from __future__ import annotations

import hashlib
import importlib.util
from pathlib import Path

from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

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

__all__ = ["run_frames", "NEED_GAINS", "NEED_PHYSICS", "EVENT", "LIMIT", "PHASE_BEGIN",
           "PHASE_MOVE", "PHASE_STEPPED", "PHASE_END", "MAX_FRAMES"]

NEED_PHYSICS = 0
"""The current frame's contacts need pymunk: ask the spaces of ``s.need`` about the state of
``s.phase``, write the answers into ``s.pymunk``, then resume with ``s.phase``."""
EVENT = 1
"""A frame finished in which a reset starts or a trial ends."""
LIMIT = 2
"""``max_frames`` frames finished without either."""
NEED_GAINS = 3
"""The frame's gains come from outside: write them into ``s.g_*``, resume with PHASE_MOVE."""

PHASE_BEGIN = 0
"""A new frame."""
PHASE_MOVE = 1
"""The gains are known: move the users."""
PHASE_STEPPED = 2
"""pymunk has answered about the frame's step."""
PHASE_END = 3
"""pymunk has answered about the frame's end state (after an undone step)."""

MAX_FRAMES = 100_000
"""Frames per call at most (an event or a contact usually comes first)."""


@njit(cache=True, inline="always")
def _begin(s, pm, vm, c):
    """A frame up to the decision: entries, moving obstacles."""
    for b in range(s.live.shape[0]):
        s.first[b] = s.frames[b] == 0
    prepare_frame(s, c, c.authors, c.tracked)
    if pm.k:
        advance_moving(s, pm, c)
        place_moving(s.live, pm)
    if vm.k:
        advance_moving(s, vm, c)
        place_moving(s.live, vm)


@njit(cache=True, inline="always")
def _move(s, pm, c):
    """The poses from the gains; the other users' bodies move with them (lockstep)."""
    apply_motion(s, c, c.authors, c.tracked)
    if c.users > 1:
        place_users(s.live, s, pm, c, True)


@njit(cache=True, inline="always")
def _classify(s, sel, pm, vm, c, reference):
    """Measure and classify the contacts of the slots with ``sel``; True if pymunk must tell."""
    measure(sel, s.phys, pm, s.dist, D_STATIC, pm.use_index)
    measure(sel, s.virt, vm, s.dist, D_VIRTUAL_STATIC, vm.use_index)
    classify(sel, s, c, reference)
    return s.need[0] or s.need[1]


@njit(cache=True, inline="always")
def _undo(s, pm, vm, c):
    """A frame after its contacts: undo or consume, then the users and obstacles an undo put
    back; True if some slot's end state must be asked anew (:func:`affected_groups`)."""
    undo_frame(s, pm, c, c.tracked)
    if c.users > 1:  # an undone step puts a user back: so does their body for the others
        place_users(s.live, s, pm, c, False)
    if not affected_groups(s, c.users):
        return False
    if vm.k:
        hold_path_synced(s.bad, s, vm)
    return True


@njit(cache=True, inline="always")
def _finish(s, pm, c):
    """The frame's end: contacts counted, the trigger, metrics; True on an event."""
    end_frame(s, pm, c)
    record_metrics(s, c)
    for b in range(s.live.shape[0]):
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
    files = [here / "loop.py", here / "frame.py", here / "state.py", here.parent / "observation.py",
             here.parent / "world.py"]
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
    def run_frames(cstate, s, pm, vm, c, resume, max_frames, reference):
        """Run frames of every live slot until a pause: ``(code, frames finished)``.

        ``cstate``: the controller's compiled state, or None (the gains from outside:
        :data:`NEED_GAINS`); ``s``, ``pm``, ``vm``, ``c``: :mod:`walker.simulation.state`;
        ``resume``: :data:`PHASE_BEGIN` for a new frame, else where the last call paused;
        ``reference``: pymunk answers every contact.
        """
        n = len(stamp) * 0  # the sources' digest is part of the cache key (_sources_stamp)
        # borrowed views: the caller keeps the arrays alive for the call, and numba's atomic
        # reference counting of them, at every call and tuple access, cost ~60 % of a frame
        state, s, pm, vm, c = _borrowed((cstate, s, pm, vm, c))
        phase = resume
        while True:
            if phase == PHASE_BEGIN:
                if n >= max_frames:
                    return LIMIT, n
                _begin(s, pm, vm, c)
                if cstate is None:  # pruned at compile time either way
                    s.phase[0] = PHASE_MOVE
                    return NEED_GAINS, n
                compiled_decide(state)
                phase = PHASE_MOVE
            if phase == PHASE_MOVE:
                _move(s, pm, c)
                if _classify(s, s.live, pm, vm, c, reference):
                    s.phase[0] = PHASE_STEPPED
                    return NEED_PHYSICS, n
                phase = PHASE_STEPPED
            if phase == PHASE_STEPPED:
                resolve(s.live, s)
                if _undo(s, pm, vm, c) and _classify(s, s.affected, pm, vm, c, reference):
                    s.phase[0] = PHASE_END
                    return NEED_PHYSICS, n
                phase = PHASE_END
            resolve(s.affected, s)
            for b in range(s.live.shape[0]):
                s.affected[b] = False
            n += 1
            if _finish(s, pm, c):
                return EVENT, n
            phase = PHASE_BEGIN

    return run_frames


run_frames = _compile_run_frames(_sources_stamp())
