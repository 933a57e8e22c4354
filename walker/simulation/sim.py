"""The frame loop: many trials in lockstep, one compiled kernel call per stage per frame.

:class:`BatchSimulation` runs ``n_slots`` trials at once. A trial of N users (``user.count``,
docs/model.md#users) takes N consecutive *slots*, one per user; every frame runs the stages of
:mod:`walker.simulation.frame` for all live slots at once (the controller decides for the whole
batch, pymunk steps one space per 31 slots), so Python's overhead is paid once per frame, not once
per trial. The users of a trial share the physical room: each slot's physical environment holds
the other users' bodies as moving obstacles, put where those users are in every frame. When every
user of a trial is done, its :class:`TrialResult` rows are yielded and the next pending trial is
loaded into its slots. A trial's results do not depend on the slots it ran in, on the other trials
of the batch or on the batch size: trials never interact (physics filters, per-slot controller
state).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import time
from collections import OrderedDict
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from walker.defaults import (
    CONTACT_MARGIN_M,
    ESCAPE_CHAIN_MAX,
    ESCAPE_REPEAT_RAD,
    MAX_RESETS_WITHOUT_PROGRESS,
    MOVING_MAX_STILL_PAUSES,
    MOVING_WALK_AFTER_PAUSES,
    PHYSICAL_PAUSE_EXTRA_FRAMES,
    POST_DYNAMIC_RESET_FRAMES,
    VIRTUAL_PAUSE_EXTRA_FRAMES,
)
from walker.errors import ConfigError
from walker.geometry.float32 import turn_step_f32
from walker.geometry.visindex import engine_index
from walker.observation import EnvView, Gains, Observation, readonly_view
from walker.paths import TrialPath, generate_group, generate_trial, path_rng
from walker.protocol import ControllerProtocol, ResetPolicyProtocol, check_protocol
from walker.resets.base import ResetPolicy
from walker.resets.escape import EscapeRule, escape_directions, escape_lookahead_m, escape_margin_rad
from walker.simulation import frame as K
from walker.simulation import loop as L
from walker.simulation.compiling import compile_seconds
from walker.simulation.drivers import Driver, SimulatedWalker
from walker.simulation.physics import BatchSpace, Contacts, Role
from walker.simulation.results import METRIC_FIELDS, RESULT_FIELDS, TrialResult
from walker.simulation.state import (
    EnvArrays,
    EnvGeometry,
    FrameConstants,
    ResetArrays,
    ResetConstants,
    SlotArrays,
)
from walker.types import ContactEvent, Pose, ResetEvent, SimulationRules
from walker.world import Environment, ObjectKind, World

if TYPE_CHECKING:  # controllers import walker; a runtime import here would be circular
    from walker.controllers.base import BaseController

__all__ = ["TrialResult", "SimOptions", "BatchSimulation", "RESULT_FIELDS", "METRIC_FIELDS"]

PARKING_DISTANCE_M = 1000.0
"""A user who has finished their path leaves the room: their body waits this far beyond the
physical room's bounding box until the trial ends (docs/model.md#users)."""
_SHAPE_NAMES = {Role.HULL: "body", Role.BUFFER: "buffer", Role.CENTRE: "centre"}
_CAUSE = {ObjectKind.WALL: 0, ObjectKind.OBSTACLE: 0, ObjectKind.MOVING: 1, ObjectKind.USER: 2}

@dataclass(frozen=True, slots=True, kw_only=True)
class SimOptions:
    """Switches of the loop itself (controller and policy options live with them)."""

    antiparallel_fix: bool = True
    """Treat a reset target exactly behind the user as a half turn
    (docs/differences.md#antiparallel); ``False`` reproduces the authors' degenerate zero-gain
    reset."""
    hull_check: bool = False
    """Force the whole-body rules whatever the world file says: ``contact="body"`` with the corner
    normal and the reset escape, which the whole-body check needs (a user beside a box corner
    could otherwise be trapped). The default rules of a world file are these already; the paper's
    world files choose the authors' centre-only check (:class:`walker.types.SimulationRules`)."""
    trace: bool = False
    """Record a per-frame trace of every trial."""
    users: int | None = None
    """Users per trial, overriding the world file's ``user.count`` (``None``: the world's)."""
    fused: bool = True
    """Run many frames per call into the loop (:mod:`walker.simulation.loop`) when the controller
    offers a compiled decision and nothing is traced; ``False`` runs :meth:`BatchSimulation.step`
    frame by frame. The results are the same either way."""
    rng: str | None = None
    """Force the random stream of ``waypoints`` paths (``path.rng``: ``"numpy"`` or
    ``"c_rand"``, docs/model.md#c-rand); ``None`` keeps the world's. Other path models have no
    such choice and are left alone (:func:`walker.paths.check_rng` tells whether a world can)."""
    arithmetic: str | None = None
    """Force ``simulation.arithmetic`` (``"float64"`` or ``"authors"``,
    docs/model.md#arithmetic); ``None`` keeps the world's."""

    def __post_init__(self) -> None:
        from walker.defaults import ARITHMETIC_MODES, PATH_RNGS

        if self.rng is not None and self.rng not in PATH_RNGS:
            raise ValueError(f"rng must be one of {PATH_RNGS} or None, got {self.rng!r}")
        if self.arithmetic is not None and self.arithmetic not in ARITHMETIC_MODES:
            raise ValueError(f"arithmetic must be one of {ARITHMETIC_MODES} or None, "
                             f"got {self.arithmetic!r}")

    def rules_for(self, world: World) -> SimulationRules:
        """The rules a trial of ``world`` runs under (the world's, unless forced here)."""
        rules = world.rules
        if self.hull_check:
            rules = dataclasses.replace(rules, contact="body", facing_normal="corner",
                                        reset_escape=True)
        if self.arithmetic is not None and rules.arithmetic != self.arithmetic:
            rules = dataclasses.replace(rules, arithmetic=self.arithmetic)
        return rules

    def world_for(self, world: World) -> World:
        """``world`` as its trials run: :meth:`rules_for` and a forced ``rng`` applied (the same
        object when nothing is forced)."""
        rules = self.rules_for(world)
        path = world.path
        if (self.rng is not None and path.model == "waypoints"
                and path.params.get("rng") != self.rng):
            path = dataclasses.replace(path, params=MappingProxyType({**path.params,
                                                                      "rng": self.rng}))
        if rules is world.rules and path is world.path:
            return world
        return dataclasses.replace(world, rules=rules, path=path)


def _defined_in(cls: type, name: str) -> type | None:
    """The class of ``cls``'s MRO that defines attribute ``name``."""
    return next((k for k in cls.__mro__ if name in vars(k)), None)


class _Moving:
    """Moving-obstacle state of one environment for all slots."""

    def __init__(self, env: Environment, n_slots: int, *, virtual: bool) -> None:
        self.env = env
        self.k = k = len(env.moving_obstacles)
        self.sync = np.full(k, K.SYNC_FRAME, dtype=np.int64)
        self.loop = np.array([m.loop for m in env.moving_obstacles], dtype=np.bool_)
        self.orca = [j for j, m in enumerate(env.moving_obstacles) if m.motion == "orca"]
        for j, m in enumerate(env.moving_obstacles):
            if m.motion == "user":
                self.sync[j] = K.SYNC_USER
        cap = max([1] + [len(m.trajectory) for m in env.moving_obstacles if m.trajectory is not None])
        self.tracks = np.zeros((n_slots, k, cap, 2))
        self.track_len = np.ones((n_slots, k), dtype=np.int64)
        self.idx = np.zeros((n_slots, k), dtype=np.int64)
        self.pause = np.zeros((n_slots, k), dtype=np.int64)
        self.still = np.zeros((n_slots, k), dtype=np.int64)
        self.cool = np.zeros((n_slots, k), dtype=np.int64)
        self.centres = np.zeros((n_slots, k, 2))
        self.old_centres = np.zeros((n_slots, k, 2))
        self.released = np.zeros(n_slots, dtype=np.int64)
        self.segs, self.ring_xy = env.slot_arrays(n_slots)
        index = engine_index(env, use=None if virtual else False)
        self.arrays = EnvArrays(
            k=k, sync=self.sync, loop=self.loop, tracks=self.tracks, track_len=self.track_len,
            idx=self.idx, pause=self.pause, still=self.still, cool=self.cool,
            centres=self.centres, old_centres=self.old_centres, released=self.released,
            radii=np.ascontiguousarray(env.moving_radii, dtype=np.float64),
            sides=np.ascontiguousarray(env.moving_sides, dtype=np.int64), segs=self.segs,
            ring_xy=self.ring_xy, geo=EnvGeometry(
                ring_off=env.ring_off, seg_obj=env.seg_obj, obj_kind=env.obj_kind,
                n_segs=int(env.n_segs), n_rings=int(env.n_rings),
                n_static_segs=int(env.n_static_segs), n_static_rings=int(env.n_static_rings),
                ring_static=int(env.ring_off[env.n_static_rings])), use_index=index.use,
            ix=index.arrays, h=np.zeros(16))
        """The environment as the loop's kernels take it (:class:`walker.simulation.state.EnvArrays`):
        the same arrays; ``use_index`` only for the virtual world (the physical one is small)."""

    def load(self, b: int, trial: TrialPath) -> None:
        tracks = []
        for j, m in enumerate(self.env.moving_obstacles):
            if m.motion == "orca":
                tracks.append(trial.virtual_tracks[self.orca.index(j)])
                self.sync[j] = K.SYNC_PATH if trial.virtual_tracks_sync == "path" else K.SYNC_FRAME
            elif m.motion == "user":  # placed by the simulation (BatchSimulation._place_users)
                tracks.append(np.zeros((1, 2)))
            else:
                tracks.append(m.trajectory)
        need = max([1] + [len(t) for t in tracks])
        if need > self.tracks.shape[2]:
            grown = np.zeros((self.tracks.shape[0], self.k, need, 2))
            grown[:, :, : self.tracks.shape[2]] = self.tracks
            self.tracks = grown
            self.arrays = self.arrays._replace(tracks=grown)
        for j, t in enumerate(tracks):
            self.tracks[b, j, : len(t)] = t
            self.track_len[b, j] = len(t)
            self.centres[b, j] = t[0]
        self.old_centres[b] = self.centres[b]
        self.released[b] = 0
        self.idx[b] = 0
        self.pause[b] = 0
        self.still[b] = 0
        self.cool[b] = 0


class BatchSimulation:
    """Run trials of one world with one controller and reset policy, ``n_slots`` at a time.

    Parameters
    ----------
    world : World
        Its rules (:attr:`World.rules`, possibly forced by ``options``) govern contact, resets and
        moving obstacles; controllers and policies are bound to the world with those rules, and
        paths are drawn from it (``options.rng`` applied, :meth:`SimOptions.world_for`).
    controller : BaseController
        Bound to this batch by the simulation (``bind`` then ``start_trial`` per trial).
    policy : ResetPolicy
    seed : int
        Run seed; trial k's start poses and path come from ``(seed, k)`` (:mod:`walker.paths`).
    n_slots : int
        Trials in lockstep (1 for a single trial); a trial of N users takes N slots.
    options : SimOptions
    driver : Driver
        Where the user's motion and the gains come from (:mod:`walker.simulation.drivers`):
        the simulated walker by default; others walk trials frame by frame in a
        :class:`~walker.simulation.drivers.Session`.
    """

    def __init__(
        self,
        world: World,
        controller: BaseController,
        policy: ResetPolicy,
        *,
        seed: int,
        n_slots: int = 16,
        options: SimOptions | None = None,
        driver: Driver | None = None,
    ) -> None:
        if n_slots < 1:
            raise ValueError(f"n_slots must be >= 1, got {n_slots}")
        self.options = options or SimOptions()
        self.driver = driver if driver is not None else SimulatedWalker()
        if not isinstance(self.driver, Driver):
            raise ConfigError(f"{self.driver!r} is not a walker driver (it needs the attributes "
                              "name, tracked and gains: walker.simulation.drivers.Driver)")
        check_protocol(controller, ControllerProtocol, "controller")
        check_protocol(policy, ResetPolicyProtocol, "reset policy")
        users = self.options.users or world.user.count
        world = self.options.world_for(world)
        rules = world.rules
        if users > 1 and path_rng(world) == "c_rand":
            raise ConfigError("rng 'c_rand' draws the paths of one user (the authors' simulator "
                              f"has one); got {users} users")
        if users != world.user.count:
            world = dataclasses.replace(world, user=dataclasses.replace(world.user, count=users))
        self.path_world = world
        """The world its paths are drawn from (:meth:`generate`): the world with the run's options
        applied, without the other users' bodies that :attr:`world`'s physical room holds."""
        if users > 1:  # the other users' bodies join each user's physical world
            world = dataclasses.replace(
                world, physical=world.physical.with_users(users - 1, world.user.radius_m))
        self.world = world
        self.rules = rules
        self.users = users
        self.controller = controller
        self.policy = policy
        self.seed = int(seed)
        self.n_trials = n_slots
        self.n_slots = B = n_slots * users
        user = world.user
        self.dt = user.timestep_s
        self.n_turn = user.reset_frames
        # simulation.arithmetic: authors: the reset turn in the authors' float32 (frame.start_resets)
        self._authors_turn_step = float(turn_step_f32(user.turn_speed_rad_per_s, user.timestep_s))
        # ... and the pose update's cos of the authors' build of this controller
        self._authors_double_cos = controller.authors_pose_cos == "double"
        # the kernels' authors switch: True, or None (not False) for float64, so that numba
        # compiles no float32 branch (frame.prepare_frame)
        self._authors = True if self.rules.authors_arithmetic else None
        controller.bind(world, B)
        policy.bind(world, B)
        # the user is a body circle and a buffer circle in both spaces; their contacts are what
        # the loop counts and resets on (docs/model.md#contact-truth)
        self.phys_space = BatchSpace(world.physical, B, hull_radius_m=user.radius_m,
                                     buffer_radius_m=user.trigger_distance_m)
        self.virt_space = BatchSpace(world.virtual, B, hull_radius_m=user.radius_m,
                                     buffer_radius_m=user.trigger_distance_m)
        self.pm = _Moving(world.physical, B, virtual=False)
        self.vm = _Moving(world.virtual, B, virtual=True)
        # slot b = trial g's user u, b = g·users + u; its bodies j = 0..users-2 are the others
        slot = np.arange(B)
        group, member = slot // users, slot % users
        self.others = np.ascontiguousarray(
            (group * users)[:, None] + (member[:, None] + 1 + np.arange(users - 1)) % users)
        self.first_body = self.pm.k - (users - 1)
        # what a centre-only check keeps the centre out of: everything but the other users
        env = world.physical
        self._solid_rings = env.n_rings - (users - 1)
        self._solid_segs = int(env.n_segs - env.moving_sides[self.first_body:].sum())
        x0, y0, x1, y1 = world.physical.bounds
        self.park = (x1 + PARKING_DISTANCE_M, y1 + PARKING_DISTANCE_M)
        self._center = world.physical.center
        pause = self.n_turn + PHYSICAL_PAUSE_EXTRA_FRAMES
        bounded = rules.moving_pause == "bounded"
        # virtual obstacles' pauses never restart (the virtual world is frozen while resetting)
        self._max_still = MOVING_MAX_STILL_PAUSES * pause if bounded else np.iinfo(np.int64).max
        self._walk_after = MOVING_WALK_AFTER_PAUSES * pause
        # --- per-slot state (see walker.simulation.frame for the meaning of each array) -------------------
        z = np.zeros
        self.live = z(B, dtype=np.bool_)
        self.path_index = np.full(B, -1, dtype=np.int64)
        self.phys, self.virt = z((B, 3)), z((B, 3))
        self.old_phys, self.old_virt = z((B, 3)), z((B, 3))
        self.prev, self.entry, self.delta = z((B, 3)), z((B, 3)), z((B, 3))
        self.tracked, self.turn_left = z((B, 3)), z((B, 2))
        self.entries = z((B, 1, 3))
        self.n_entries = z(B, dtype=np.int64)
        self.cursor = z(B, dtype=np.int64)
        self.queue = z((B, self.n_turn + 1, 3))
        self.q_pos, self.q_len = z(B, dtype=np.int64), z(B, dtype=np.int64)
        self.mode = z(B, dtype=np.int64)
        self.reset_timer, self.post_dyn = z(B, dtype=np.int64), z(B, dtype=np.int64)
        self.reset_gain, self.reset_turn = z(B), z(B)
        self.last_reset_xy = np.full((B, 2), np.nan)
        # the directions of each slot's current chain of resets (the reset escape's memory)
        self.chain_dirs = z((B, ESCAPE_CHAIN_MAX, 2))
        self.chain_n = z(B, dtype=np.int64)
        self._freeze = policy.execution == "freeze"
        self._exact = policy.execution == "exact"
        self.flag = z(B, dtype=np.bool_)
        self.decide, self.from_path = z(B, dtype=np.bool_), z(B, dtype=np.bool_)
        self.start, self.done = z(B, dtype=np.bool_), z(B, dtype=np.bool_)
        self.frames, self.reset_frames = z(B, dtype=np.int64), z(B, dtype=np.int64)
        self.resets, self.undone = z(B, dtype=np.int64), z(B, dtype=np.int64)
        self.vcontacts = z(B, dtype=np.int64)
        # the frame's contacts (K.CONTACT_NAMES), what pymunk answered, the centre's signed
        # distances (K.D_*), which slots were undone and whose end state was asked anew
        self.code = z((B, K.N_CONTACTS), dtype=np.int64)
        self.contact = z((B, K.N_CONTACTS), dtype=np.bool_)
        self.pymunk = z((B, K.N_CONTACTS), dtype=np.bool_)
        self.dist = z((B, 4))
        self.bad = z(B, dtype=np.bool_)
        self.affected = z(B, dtype=np.bool_)
        self.colliding = z(B, dtype=np.bool_)
        self.collisions, self.collision_frames = z(B, dtype=np.int64), z(B, dtype=np.int64)
        self.escaped = z(B, dtype=np.int64)
        self.guarded = z(B, dtype=np.int64)
        self.acc = z((B, K.METRIC_SLOTS))
        self.clear_now = z(B)
        self.by_cause = z((B, 3), dtype=np.int64)  # resets: static, moving, user
        self.user_index = z(B, dtype=np.int64)
        self._waiting: list[TrialResult | None] = [None] * B
        self.others_pose = z((B, users - 1, 3))
        self.others_present = z((B, users - 1), dtype=np.bool_)
        self.vdist, self.pdist = z(B), z(B)
        self.stall = z(B, dtype=np.int64)
        self.status = ["ok"] * B
        self.wall = z(B)
        self.first = z(B, dtype=np.bool_)
        self.generation_time_s = 0.0
        """Wall time spent generating paths (excluded from frame-rate benchmarks)."""
        self._carry = None  # the previous trial's controller memory (controllers that carry it)
        self._traces: list[list[np.ndarray]] = [[] for _ in range(B)]
        self._mtraces: list[dict[str, list[np.ndarray]]] = [{} for _ in range(B)]
        self._reset_log: list[list[ResetEvent]] = [[] for _ in range(B)]
        self._contact_log: list[list[ContactEvent]] = [[] for _ in range(B)]
        self.obs = Observation(
            decide=readonly_view(self.decide),
            first_frame=readonly_view(self.first),
            physical_pose=readonly_view(self.phys),
            virtual_pose=readonly_view(self.virt),
            virtual_delta=readonly_view(self.delta),
            physical=EnvView(env=world.physical, segs=readonly_view(self.pm.segs),
                             ring_xy=readonly_view(self.pm.ring_xy),
                             moving_centres=readonly_view(self.pm.centres)),
            virtual=EnvView(env=world.virtual, segs=readonly_view(self.vm.segs),
                            ring_xy=readonly_view(self.vm.ring_xy),
                            moving_centres=readonly_view(self.vm.centres),
                            moving_hidden=world.virtual_moving_hidden),
            user=user,
            others_pose=readonly_view(self.others_pose),
            others_present=readonly_view(self.others_present),
        )
        self._fused = self._compiled_state() if self.options.fused and not self.options.trace \
            else None
        """The controller's compiled state for the loop (None: its gains come from Python)."""
        # the compiled decision writes the controller's gain buffers: the loop reads those
        gains = controller.gains if self._fused is not None else Gains.identity(B)
        self.g_rot, self.g_trans = gains.rotation, gains.translation
        self.g_curv = gains.curvature_rad_per_s
        self.need, self.phase = z(2, dtype=np.bool_), z(1, dtype=np.int64)
        self.s = SlotArrays(**{f: getattr(self, f) for f in SlotArrays._fields})
        """The batch state as the loop's kernels take it (the same arrays as the attributes)."""
        self.c = FrameConstants(
            dt=float(self.dt), authors=self._authors,
            authors_double_cos=bool(self._authors_double_cos),
            tracked=True if self.driver.tracked else None,
            max_still=int(self._max_still), walk_after=int(self._walk_after),
            body=bool(rules.body), corner_normal=bool(rules.corner_normal),
            radius_m=float(user.radius_m), trigger_m=float(user.trigger_distance_m),
            margin_m=float(CONTACT_MARGIN_M), cx=float(self._center[0]),
            cy=float(self._center[1]), park_x=float(self.park[0]), park_y=float(self.park[1]),
            first_body=int(self.first_body), users=int(self.users),
            solid_segs=int(self._solid_segs), solid_rings=int(self._solid_rings))
        self._reset_arrays = ResetArrays(
            **{f: getattr(self, f) for f in ResetArrays._fields if f[:3] not in ("pm_", "vm_")},
            pm_pause=self.pm.pause, pm_cool=self.pm.cool, vm_pause=self.vm.pause)
        self.r = ResetConstants(
            n_turn=int(self.n_turn), turn_step=float(user.turn_step_rad),
            antiparallel_fix=bool(self.options.antiparallel_fix), freeze=bool(self._freeze),
            exact=bool(self._exact), post_dyn_frames=int(POST_DYNAMIC_RESET_FRAMES),
            pause_v_extra=int(VIRTUAL_PAUSE_EXTRA_FRAMES),
            pause_p_extra=int(PHYSICAL_PAUSE_EXTRA_FRAMES), authors=self._authors,
            authors_turn_step=self._authors_turn_step)

    def _compiled_state(self):
        """The controller's state for :func:`walker.observation.compiled_decide`, or ``None`` if
        it has no compiled decision (its :meth:`decide` is then called every frame)."""
        cls = type(self.controller)
        if _defined_in(cls, "decide") is not _defined_in(cls, "compiled_state"):
            return None  # a subclass decides anew: its compiled state would be its parent's
        return self.controller.compiled_state(self.obs)

    def fused_arguments(self) -> tuple | None:
        """The arguments :meth:`advance` gives the frame loop's first call
        (:func:`walker.simulation.loop.run_frames`), ``None`` where this simulation's controller
        decides in Python (for :func:`walker.simulation.compiling.warm_up`)."""
        if self._fused is None:
            return None
        return (self._fused, self.s, self.pm.arrays, self.vm.arrays, self.c, L.PHASE_BEGIN,
                L.MAX_FRAMES, False)

    def advance(self) -> int:
        """Advance every live slot by one frame or more, stopping after the first frame in which
        a reset starts or a trial ends; the number of frames. Many frames per call into the
        loop (:attr:`SimOptions.fused`, nothing traced), else one :meth:`step`."""
        if self.options.trace or not self.options.fused:
            self.step()
            return 1
        return self._run(self._fused, L.MAX_FRAMES, reference=False)

    def step(self) -> None:
        """Advance every live slot by one frame: the controller's :meth:`decide` in Python, and
        pymunk asked for every contact (the reference the faster :meth:`advance` equals)."""
        self._run(None, 1, reference=True)
        if self.options.trace:
            self._record()

    def _run(self, cstate, max_frames: int, *, reference: bool, resume: int = L.PHASE_BEGIN,
             pause_for_gains: bool = False) -> int | None:
        """Frames through :func:`walker.simulation.loop.run_frames` from ``resume``, answering its
        pauses: the gains from Python (:meth:`frame_gains`), pymunk's contacts; then the resets
        that start. The frames run, or ``None`` with ``pause_for_gains`` when the loop waits for
        gains (resume with :data:`~walker.simulation.loop.PHASE_MOVE` once :meth:`take_gains`
        has them)."""
        s, pm, vm, c = self.s, self.pm.arrays, self.vm.arrays, self.c
        total = 0
        while True:
            code, n = L.run_frames(cstate, s, pm, vm, c, resume, max_frames, reference)
            total += n
            if code == L.NEED_GAINS:
                if pause_for_gains:
                    return None
                self.take_gains(self.frame_gains())
                resume = L.PHASE_MOVE
            elif code == L.NEED_PHYSICS:
                resume = int(self.phase[0])
                self._ask_pymunk(resume == L.PHASE_STEPPED, physical=bool(self.need[0]),
                                 virtual=bool(self.need[1]))
            else:
                break
        self._after_frame()
        return total

    def take_gains(self, gains: Gains) -> None:
        """This frame's gains into the loop's gain arrays (read for the slots in normal mode)."""
        np.copyto(self.g_rot, gains.rotation)
        np.copyto(self.g_trans, gains.translation)
        np.copyto(self.g_curv, gains.curvature_rad_per_s)

    def frame_gains(self):
        """This frame's gains when they come from Python: the driver's
        (:mod:`walker.simulation.drivers`; the simulated walker's are the controller's
        :meth:`decide`)."""
        return self.driver.gains(self)

    def _ask_pymunk(self, stepped: bool, *, physical: bool = True, virtual: bool = True) -> None:
        """pymunk's contacts of every slot into :attr:`pymunk` (docs/model.md#contact-truth):
        ``stepped``, the frame's step (each body moved from its old pose to its new one); else
        where the bodies are now (the end of a frame whose step was undone). A space not asked
        leaves its columns as they were (nobody reads them)."""
        if physical:
            c = self._contacts_of(self.phys_space, self.old_phys, self.phys, self.pm, stepped)
            self.pymunk[:, K.C_BODY_STATIC] = c.body_static
            self.pymunk[:, K.C_BODY_MOVING] = c.body_moving
            self.pymunk[:, K.C_BUFFER] = c.buffer
        if virtual:
            c = self._contacts_of(self.virt_space, self.old_virt, self.virt, self.vm, stepped)
            self.pymunk[:, K.C_VIRTUAL_BODY] = c.body_static | c.body_moving
            self.pymunk[:, K.C_VIRTUAL_BUFFER] = c.buffer

    def _contacts_of(self, space: BatchSpace, old: np.ndarray, new: np.ndarray, m: _Moving,
                     stepped: bool) -> Contacts:
        if stepped:
            space.step(old[:, :2], new[:, :2], self.dt, m.old_centres, m.centres)
        else:
            space.place(new[:, :2], m.centres, self.dt)
        return space.contacts()

    # --- trials in and out -----------------------------------------------------------------------
    def _load(self, b: int, trial: TrialPath) -> None:
        n = len(trial.entries)
        if n == 0:
            raise ValueError(f"trial {trial.path_index}: the virtual path has no entries")
        if n > self.entries.shape[1]:
            grown = np.zeros((self.n_slots, max(n, int(self.entries.shape[1] * 1.25)), 3))
            grown[:, : self.entries.shape[1]] = self.entries
            self.entries = grown
            self.s = self.s._replace(entries=grown)
        self.entries[b, :n] = trial.entries
        self.n_entries[b] = n
        self.path_index[b] = trial.path_index
        self.user_index[b] = trial.user
        self.by_cause[b] = 0
        self.acc[b] = 0.0
        for lo, hi in ((K.M_MIN_GT, K.M_MAX_GT), (K.M_MIN_GR, K.M_MAX_GR),
                       (K.M_MIN_CURV, K.M_MAX_CURV)):
            self.acc[b, lo], self.acc[b, hi] = np.inf, -np.inf
        self.last_reset_xy[b] = np.nan
        self.chain_n[b] = 0
        ps, vs = trial.physical_start, trial.virtual_start
        if self.rules.authors_arithmetic:  # the authors keep their float32 headings unwrapped
            self.phys[b] = [float(np.float32(v)) for v in (ps.x_m, ps.y_m, ps.heading_rad)]
            self.virt[b] = [float(np.float32(v)) for v in (vs.x_m, vs.y_m, vs.heading_rad)]
        else:
            self.phys[b] = (ps.x_m, ps.y_m, math.remainder(ps.heading_rad, 2 * math.pi))
            self.virt[b] = (vs.x_m, vs.y_m, math.remainder(vs.heading_rad, 2 * math.pi))
        self.prev[b] = (vs.x_m, vs.y_m, vs.heading_rad)
        for a in (self.cursor, self.q_pos, self.q_len, self.mode, self.reset_timer, self.post_dyn,
                  self.frames, self.reset_frames, self.resets, self.undone, self.vcontacts,
                  self.stall, self.collisions, self.collision_frames, self.escaped,
                  self.guarded):
            a[b] = 0
        self.flag[b] = False
        self.colliding[b] = False
        self.status[b] = "ok"
        self.vdist[b] = self.pdist[b] = self.wall[b] = 0.0
        for m in (self.pm, self.vm):
            if m.k:
                m.load(b, trial)
                K.place_moving(self._one(b), m.arrays)
        self._traces[b] = []
        self._mtraces[b] = {"physical": [], "virtual": []}
        self._reset_log[b] = []
        self._contact_log[b] = []
        self.controller.start_trial(b)
        if self._carry is not None and self.controller.carries_memory:
            self.controller.restore_memory(b, self._carry)
        self.policy.start_trial(b)
        self.live[b] = True

    def _one(self, b: int) -> np.ndarray:
        mask = np.zeros(self.n_slots, dtype=np.bool_)
        mask[b] = True
        return mask

    def _result(self, b: int) -> TrialResult:
        trace = np.vstack(self._traces[b]) if self.options.trace and self._traces[b] else None
        mt = resets = contacts = None
        if self.options.trace:
            mt = {k: np.stack(v) for k, v in self._mtraces[b].items() if v}
            resets, contacts = tuple(self._reset_log[b]), tuple(self._contact_log[b])
        return TrialResult(
            world=self.world.label, controller=self.controller.name,
            reset_policy=self.policy.name, path=int(self.path_index[b]), seed=self.seed,
            resets=int(self.resets[b]), virtual_distance_m=float(self.vdist[b]),
            physical_distance_m=float(self.pdist[b]), frames=int(self.frames[b]),
            reset_frames=int(self.reset_frames[b]), undone_frames=int(self.undone[b]),
            virtual_contact_frames=int(self.vcontacts[b]), collisions=int(self.collisions[b]),
            collision_frames=int(self.collision_frames[b]), escaped_resets=int(self.escaped[b]),
            guarded_resets=int(self.guarded[b]),
            pause_releases=int(self.pm.released[b] + self.vm.released[b]),
            sim_time_s=float(self.frames[b] * self.dt), wall_time_s=float(self.wall[b]),
            status=self.status[b], trace=trace, moving_trace=mt, reset_events=resets,
            contact_events=contacts, users=self.users,
            user=int(self.user_index[b]), resets_static=int(self.by_cause[b, 0]),
            resets_moving=int(self.by_cause[b, 1]), resets_user=int(self.by_cause[b, 2]),
            metrics=self._metrics(b),
        )

    def _metrics(self, b: int) -> dict[str, float]:
        """Slot b's :data:`METRIC_FIELDS` (docs/model.md#metrics)."""
        a, nan = self.acc[b], float("nan")
        deg = math.degrees
        frames = max(int(self.frames[b]), 1)
        between = int(self.resets[b]) + 1  # the stretches between resets, and the last one

        def extreme(v: float, scale: float = 1.0) -> float:
            return v * scale if math.isfinite(v) else nan

        walk, turn = a[K.M_N_WALK], a[K.M_N_TURN]
        return {
            "virtual_m_between_resets": float(self.vdist[b]) / between,
            "time_s_between_resets": float(self.frames[b] * self.dt) / between,
            "reset_time_s": float(self.reset_frames[b] * self.dt),
            "injected_translation_m": float(a[K.M_TRANS_M]),
            "injected_rotation_deg": deg(a[K.M_ROT_RAD]),
            "injected_curvature_deg": deg(a[K.M_CURV_RAD]),
            "translation_gain_min": extreme(a[K.M_MIN_GT]),
            "translation_gain_max": extreme(a[K.M_MAX_GT]),
            "translation_gain_mean": a[K.M_SUM_GT] / walk if walk else nan,
            "rotation_gain_min": extreme(a[K.M_MIN_GR]),
            "rotation_gain_max": extreme(a[K.M_MAX_GR]),
            "rotation_gain_mean": a[K.M_SUM_GR] / turn if turn else nan,
            "curvature_min_deg_per_s": extreme(a[K.M_MIN_CURV], deg(1.0)),
            "curvature_max_deg_per_s": extreme(a[K.M_MAX_CURV], deg(1.0)),
            "curvature_mean_abs_deg_per_s": deg(a[K.M_SUM_CURV] / walk) if walk else nan,
            "mean_distance_to_wall_m": float(a[K.M_SUM_CLEAR]) / frames,
            "mean_distance_to_center_m": float(a[K.M_SUM_CENTRE]) / frames,
            "max_distance_to_center_m": float(a[K.M_MAX_CENTRE]),
        }

    def run(self, path_indices: Iterable[int]) -> Iterator[TrialResult]:
        """Simulate trials ``path_indices`` (paths generated from the seed); yield each result
        (one per user of a trial, in user order) as soon as its trial is done.

        A controller whose memory passes from one path to the next (``carries_memory``, e.g.
        ARC's ``memory="run"``) makes the run one chain: path k is walked after paths 0..k−1,
        in one slot, starting from path k−1's memory. The chain is kept per process
        (:func:`_chain_results`), so any set of paths, in any order, in any process, gives the
        results of the serial run.
        """
        indices = [int(i) for i in path_indices]
        if self.controller.carries_memory:
            return iter(_chain_results(self, indices))
        return self.run_trials(self.generate(i) for i in indices)

    def generate(self, path_index: int) -> TrialPath | list[TrialPath]:
        """Trial ``path_index``'s start poses and virtual path(s), as this simulation walks them.

        The one place where a trial's path is drawn: from :attr:`path_world`, the world with the
        run's options applied (:meth:`SimOptions.world_for`: a forced ``rng`` and arithmetic), so
        every route (:func:`walker.simulate`, studies, worker processes, Dask workers, resumed
        runs, pictures) walks the same path. One :class:`TrialPath`, or one per user.
        """
        if self.users == 1:
            return generate_trial(self.path_world, self.seed, path_index)
        return generate_group(self.path_world, self.seed, path_index, self.users)

    def run_trials(self, trials: Iterable[TrialPath | Sequence[TrialPath]]
                   ) -> Iterator[TrialResult]:
        """Simulate the given trials (e.g. hand-made or pre-recorded paths): a TrialPath each,
        or for several users a sequence of one TrialPath per user. Yield each result as soon as
        its trial is done; trials are taken from the iterable only when slots free up.

        With a controller that ``carries_memory`` the trials are walked one after the other in
        the order given (one user, one slot only), each starting from the previous one's memory.
        """
        if not isinstance(self.driver, SimulatedWalker):
            raise ValueError(f"the {self.driver.name} driver walks trials frame by frame from "
                             "outside: use walker.simulation.drivers.Session")
        carries = self.controller.carries_memory
        if carries and (self.n_slots != 1 or self.users != 1):
            raise ValueError(f"controller {self.controller.name!r} carries its memory from one "
                             "trial to the next: run its trials one user in one slot (run() "
                             "does)")
        pending = iter(trials)
        n = self.users
        for g in range(self.n_trials):
            self._load_next(g, pending)
        while self.live.any():
            t0, c0 = time.perf_counter(), compile_seconds()
            self.advance()
            live = np.flatnonzero(self.live)
            # numba compiling on a first run is not the trial's time (docs/model.md#compilation)
            spent = time.perf_counter() - t0 - (compile_seconds() - c0)
            self.wall[live] += max(spent, 0.0) / len(live)
            finished = np.flatnonzero(self.done & self.live)
            for b in finished:
                self._waiting[b] = self._result(b)
                if carries:
                    self._carry = self.controller.memory(b)
                self.live[b] = False
            for g in sorted({int(b) // n for b in finished}):
                slots = range(g * n, (g + 1) * n)
                if self.live[g * n:(g + 1) * n].any():
                    continue  # the others walk on; a user who is done has left the room
                for b in slots:
                    yield self._waiting[b]
                    self._waiting[b] = None
                self._load_next(g, pending)

    def _load_next(self, g: int, pending: Iterator) -> None:
        """Load the next pending trial into trial slot ``g`` (its users' slots)."""
        t0, c0 = time.perf_counter(), compile_seconds()
        trial = next(pending, None)
        if trial is not None:
            group = [trial] if isinstance(trial, TrialPath) else list(trial)
            if len(group) != self.users:
                raise ValueError(f"a trial of this simulation has {self.users} users; got "
                                 f"{len(group)} paths")
            for u, t in enumerate(group):
                self._load(g * self.users + u, t)
            if self.users > 1:
                self._place_users(self._group_mask(g), set_old=True)
                self._place_users(self._group_mask(g), set_old=True)
        dt = time.perf_counter() - t0
        spent = max(dt - (compile_seconds() - c0), 0.0)  # without numba compiling
        self.wall[g * self.users:(g + 1) * self.users] += spent / self.users
        self.generation_time_s += dt

    def _group_mask(self, g: int) -> np.ndarray:
        mask = np.zeros(self.n_slots, dtype=np.bool_)
        mask[g * self.users:(g + 1) * self.users] = True
        return mask

    def _place_users(self, mask: np.ndarray, *, set_old: bool) -> None:
        """Each slot's other-user bodies (and their polygons) where those users are now."""
        K.place_users(mask, self.s, self.pm.arrays, self.c, set_old)

    def _after_frame(self) -> None:
        """The end of a frame: resets that start now, the watchdog."""
        starts = np.flatnonzero(self.start)
        if len(starts):
            self._start_resets(starts)
            for b in starts[self.stall[starts] > MAX_RESETS_WITHOUT_PROGRESS]:
                x, y = self.phys[b, :2]
                self.status[b] = (f"stuck: {self.stall[b]} resets in a row without progress at "
                                  f"physical ({x:.3f}, {y:.3f}), path entry {self.cursor[b]}")
                self.done[b] = True

    def _start_resets(self, slots: np.ndarray) -> None:
        dirs = np.array(self.policy.directions(self.obs, slots), dtype=np.float64, order="C")
        escaped_before = self.escaped[slots].copy()
        guarded = self.policy.guarded()
        if guarded is not None:
            self.guarded[slots] += np.asarray(guarded, dtype=np.bool_)
        env = self.world.physical
        # a reset that starts exactly where the slot's previous one did follows an undone first
        # step: the same direction would loop for ever, so it escapes whatever the rules
        xy = self.phys[slots, :2]
        moved = np.hypot(*(xy - self.last_reset_xy[slots]).T)  # NaN: the trial's first reset
        stalled = moved == 0.0
        self.last_reset_xy[slots] = xy
        if self.rules.reset_escape:
            # the policy's direction must be walkable; it must also not face a nearby edge when
            # the policy repeats itself (always, or in this chain of resets: docs/model.md#escape)
            repeats = self._chain_repeats(slots, dirs, moved)
            if self.policy.repeats:  # its facing direction would be chosen again at once
                repeats[:] = True
            for sel, walk_only in ((repeats, False), (~repeats, True)):
                if sel.any():
                    sub = np.ascontiguousarray(dirs[sel])
                    self._escape(slots[sel], sub, walk_only=walk_only)
                    dirs[sel] = sub
            self._chain_add(slots, dirs)
        elif stalled.any():
            sub = np.ascontiguousarray(dirs[stalled])
            self._escape(slots[stalled], sub, walk_only=True)
            dirs[stalled] = sub
        dyn = np.zeros(len(slots), dtype=np.bool_)
        for i, b in enumerate(slots):
            obj, _, _ = K.nearest_solid(self.phys[b, 0], self.phys[b, 1], self.pm.segs[b],
                                        self.pm.ring_xy[b], self.pm.arrays.geo)
            kind = env.obj_kind[obj]
            dyn[i] = kind >= ObjectKind.MOVING  # a moving obstacle or another user
            self.by_cause[b, _CAUSE[int(kind)]] += 1
            if self.options.trace:
                x, y, h = (float(v) for v in self.phys[b])
                self._reset_log[b].append(ResetEvent(
                    frame=int(self.frames[b]) - 1, physical_pose=Pose(x_m=x, y_m=y, heading_rad=h),
                    trigger=int(obj),
                    direction_rad=math.atan2(dirs[i, 1], dirs[i, 0]),
                    escaped=bool(self.escaped[b] > escaped_before[i])))
        K.start_resets(slots, dirs, dyn, self._reset_arrays, self.r, self.r.authors)

    def _chain_repeats(self, slots: np.ndarray, dirs: np.ndarray,
                       moved: np.ndarray) -> np.ndarray:
        """Which of these resets repeat their chain (docs/model.md#escape): each starts within
        the escape's look-ahead of where the slot's previous reset started (a chain; else a new
        one begins), and its direction is within ESCAPE_REPEAT_RAD of one the chain took."""
        lookahead = escape_lookahead_m(self.world.user.step_m)
        out = np.zeros(len(slots), dtype=np.bool_)
        cos_max = math.cos(ESCAPE_REPEAT_RAD)
        for i, b in enumerate(slots):
            if not moved[i] < lookahead:  # NaN: the trial's first reset
                self.chain_n[b] = 0
                continue
            n = min(int(self.chain_n[b]), ESCAPE_CHAIN_MAX)
            d = dirs[i] / max(math.hypot(*dirs[i]), 1e-300)
            out[i] = bool(n) and bool((self.chain_dirs[b, :n] @ d >= cos_max).any())
        return out

    def _chain_add(self, slots: np.ndarray, dirs: np.ndarray) -> None:
        """Each reset's final direction joins its slot's chain (the latest ESCAPE_CHAIN_MAX)."""
        for i, b in enumerate(slots):
            k = int(self.chain_n[b]) % ESCAPE_CHAIN_MAX
            self.chain_dirs[b, k] = dirs[i] / max(math.hypot(*dirs[i]), 1e-300)
            self.chain_n[b] += 1

    def _escape(self, slots: np.ndarray, dirs: np.ndarray, *, walk_only: bool) -> None:
        """The reset escape (:mod:`walker.resets.escape`) on the policy's directions."""
        env, user, rules = self.world.physical, self.world.user, self.rules
        changed = np.zeros(len(slots), dtype=np.bool_)
        rule = EscapeRule(
            n_walk=int(env.n_static_segs if rules.body else env.n_segs), n_segs=int(env.n_segs),
            seg_obj=env.seg_obj, n_objects=int(env.n_objects),
            need_m=float(user.radius_m if rules.body else 0.0),
            trigger_m=float(user.trigger_distance_m), corner_normal=bool(rules.corner_normal),
            length_m=float(escape_lookahead_m(user.step_m)),
            margin_rad=float(escape_margin_rad(user.turn_step_rad, user.timestep_s,
                                               user.walk_speed_mps)))
        escape_directions(slots, dirs, self.phys, self.pm.segs, rule, walk_only, changed)
        self.escaped[slots] += changed

    def trace_row(self, b: int) -> np.ndarray:
        """Slot b's trace row of the frame just run (columns
        :data:`walker.simulation.frame.TRACE_COLUMNS`)."""
        resetting = self.mode[b] == K.MODE_RESET
        dth, dpos = self.delta[b, 2], math.hypot(self.delta[b, 0], self.delta[b, 1])
        code = 2 if resetting else (0 if dpos else (1 if dth else 3))
        if self.decide[b]:
            g = (self.g_rot[b], self.g_trans[b], self.g_curv[b])
        else:
            g = (self.reset_gain[b], 1.0, 0.0)
        f = self.frames[b] - 1
        return np.array([f, f * self.dt, *self.phys[b], *self.virt[b], code, *g,
                         float(self.start[b]), *self.contact[b]], dtype=np.float64)

    def _record(self) -> None:
        for b in np.flatnonzero(self.live):
            row = self.trace_row(int(b))
            f = int(row[0])
            if self.contact[b].any():  # which objects: pymunk's shape queries
                for name, space in (("physical", self.phys_space), ("virtual", self.virt_space)):
                    for role, obj in space.touching(int(b)):
                        self._contact_log[b].append(ContactEvent(
                            frame=f, space=name, shape=_SHAPE_NAMES[role], obj=obj))
            self._traces[b].append(row)
            for name, m in (("physical", self.pm), ("virtual", self.vm)):
                if m.k:
                    self._mtraces[b][name].append(m.centres[b].copy())


# --- runs walked as one chain (controllers whose memory passes from path to path) -------------
@dataclass(slots=True)
class _Chain:
    results: list[TrialResult]
    memory: object = None
    """The controller's memory after ``results[-1]``."""


_CHAINS: OrderedDict[tuple, _Chain] = OrderedDict()
_MAX_CHAINS = 8


def _world_fingerprint(world: World) -> str:
    """A digest of everything a trial of ``world`` depends on."""
    h = hashlib.sha256()
    for env in (world.physical, world.virtual):
        for ring in (env.boundary, *env.obstacles):
            h.update(np.ascontiguousarray(ring, dtype=np.float64).tobytes())
            h.update(b"|")
        for m in env.moving_obstacles:
            h.update(repr((m.radius_m, m.sides, m.motion, m.loop)).encode())
            if m.trajectory is not None:
                h.update(np.ascontiguousarray(m.trajectory, dtype=np.float64).tobytes())
        h.update(b"#")
    h.update(repr((world.user, world.path.model, sorted(world.path.params.items()),
                   world.path.start, world.rules, world.physical.center)).encode())
    return h.hexdigest()


def _plugin_key(obj) -> tuple:
    return (type(obj).__module__, type(obj).__qualname__,
            tuple(sorted((k, repr(v)) for k, v in obj.params.items())))


def _chain_results(sim: BatchSimulation, indices: list[int]) -> list[TrialResult]:
    """Results of paths ``indices`` of ``sim``'s run walked as one chain (path 0, 1, 2, ... in one
    slot, each from the previous one's controller memory), extending the process's cached chain
    as far as needed. Traced runs are not cached (their traces are kept for ``indices`` only)."""
    if not indices:
        return []
    trace = sim.options.trace
    key = None if trace else (_world_fingerprint(sim.world), _plugin_key(sim.controller),
                              _plugin_key(sim.policy), sim.seed, sim.options)
    chain = _CHAINS.get(key) if key is not None else None
    if chain is None:
        chain = _Chain(results=[])
    need = max(indices)
    if len(chain.results) <= need:
        ctrl = type(sim.controller)(**dict(sim.controller.params))
        policy = type(sim.policy)(**dict(sim.policy.params))
        one = BatchSimulation(sim.world, ctrl, policy, seed=sim.seed, n_slots=1,
                              options=sim.options)
        one._carry = chain.memory
        wanted = set(indices)
        start = len(chain.results)
        for r in one.run_trials(one.generate(k) for k in range(start, need + 1)):
            if trace and r.path not in wanted:
                r = dataclasses.replace(r, trace=None, moving_trace=None)
            chain.results.append(r)
        chain.memory = one._carry
    if key is not None:
        _CHAINS[key] = chain
        _CHAINS.move_to_end(key)
        while len(_CHAINS) > _MAX_CHAINS:
            _CHAINS.popitem(last=False)
    return [chain.results[i] for i in indices]
