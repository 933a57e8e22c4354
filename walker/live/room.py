"""A live room: people in headsets walking one physical room, each redirected by the controller
(docs/live.md).

:class:`LiveRoom` holds one :class:`~walker.simulation.session.Session` of the tracked-pose
driver (:class:`~walker.simulation.drivers.TrackedPoses`) with one slot per user: the frame loop,
controllers, resets and pymunk contacts are the simulation's. The room takes poses as they arrive
(:meth:`LiveRoom.submit`), steps one frame when every connected user has sent one or a frame
period has passed (:meth:`LiveRoom.due`, :meth:`LiveRoom.step`) and answers each pose with a
``frame`` message. The safety rules (docs/live.md#safety) are applied here, before a pose reaches
the loop: it knows nothing about networks, so the tests drive it without one.

Every decision depends only on the poses applied, the joins and the leaves, in their order: the
recorder (:mod:`walker.live.record`) writes exactly those, and :func:`walker.live.record.replay`
walks them again.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from walker.controllers import make_controller
from walker.defaults import LIVE_PARAMS, MAX_USERS
from walker.errors import ConfigError
from walker.geometry import is_legal
from walker.live.protocol import Join, PoseMessage, ProtocolError, pose_fields
from walker.params import resolve_params
from walker.paths.base import sample_point, trial_streams
from walker.resets import make_reset_policy
from walker.simulation.drivers import TrackedPoses
from walker.simulation.frame import C_BODY_MOVING, C_BODY_STATIC, D_MOVING, D_STATIC
from walker.simulation.results import TrialResult
from walker.simulation.session import Session, start_trial
from walker.simulation.sim import BatchSimulation, SimOptions
from walker.types import Pose
from walker.world import World

__all__ = ["LiveRoom", "LiveSettings", "live_world", "STEP_TIMES_KEPT"]

STEP_TIMES_KEPT = 200_000
"""Step times a room keeps (37 minutes at 90 Hz)."""


@dataclass(frozen=True, slots=True)
class LiveSettings:
    """The rules of a live room (:data:`walker.defaults.LIVE_PARAMS`, docs/live.md#safety)."""

    rate_hz: float
    max_jump_m: float
    max_turn_deg: float
    late_s: float
    stale_s: float
    linger_s: float
    behind_frames: int
    warn_clearance_m: float
    max_message_bytes: int

    @classmethod
    def resolve(cls, overrides: Mapping[str, Any] | None = None) -> LiveSettings:
        return cls(**resolve_params(LIVE_PARAMS, dict(overrides or {}), owner="walker serve"))

    @property
    def period_s(self) -> float:
        return 1.0 / self.rate_hz


def live_world(world: World, users: int, rate_hz: float) -> World:
    """``world`` with ``users`` users and the live frame rate as its timestep."""
    user = dataclasses.replace(world.user, count=users, timestep_s=1.0 / rate_hz)
    return dataclasses.replace(world, user=user)


class _Snapshot(NamedTuple):
    """The room's slots after a frame, as Python values (read once per frame for every
    answer)."""

    phys: list
    virt: list
    g_rot: list
    g_trans: list
    g_curv: list
    resetting: list
    started: list
    turn: list
    gap: list
    contact: list
    live: list


@dataclass(slots=True, eq=False)
class _User:
    """One user slot of the room."""

    connected: bool = False
    walking: bool = False  # the slot walks a trial (connected, or lingering after a disconnect)
    disconnected_at: float = math.nan
    last_seq: int = -1
    last_t_s: float = -math.inf
    min_offset_s: float = math.inf  # the least (arrival − client time) seen: the clock offset
    applied: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pending: PoseMessage | None = None
    pending_at: float = math.nan
    pending_notes: list = field(default_factory=list)
    hold: str = ""  # why poses are not applied now (lost tracking, outside the room)
    was_resetting: bool = False
    trials: int = 0


class LiveRoom:
    """One physical room, ``users`` user slots, one controller (docs/live.md).

    ``world``: the physical room and the virtual world (each user walks their own copy of the
    virtual world, as in simulation). ``controller`` / ``params`` / ``reset``: as ``walker run``'s
    (the controller's default reset policy unless ``reset``). ``settings``: overrides of
    :data:`walker.defaults.LIVE_PARAMS`. ``recorder``: a :class:`walker.live.record.Recorder`
    or None. ``clock``: seconds, increasing (``time.monotonic``; the tests pass their own).
    """

    def __init__(self, world: World, controller: str, *, users: int = 1,
                 params: Mapping[str, Any] | None = None, reset: str | None = None,
                 settings: Mapping[str, Any] | None = None, seed: int = 0, recorder=None,
                 clock: Callable[[], float] = time.monotonic, trace: bool = False) -> None:
        self.settings = LiveSettings.resolve(settings)
        if not 1 <= int(users) <= MAX_USERS:
            raise ConfigError(f"walker serve: --users must be 1 to {MAX_USERS}, got {users}")
        self.users = int(users)
        self.world = live_world(world, self.users, self.settings.rate_hz)
        self.controller_name = controller
        self.params = dict(params or {})
        ctrl = make_controller(controller, **self.params)
        self.reset_name = reset or ctrl.default_reset
        self.seed = int(seed)
        self.sim = BatchSimulation(self.world, ctrl, make_reset_policy(self.reset_name),
                                   seed=self.seed, n_slots=1,
                                   options=SimOptions(users=self.users, trace=trace),
                                   driver=TrackedPoses())
        self.clock = clock
        self.recorder = recorder
        self.recording_error = ""
        self.frame_no = 0
        self.results: list[TrialResult] = []
        self._users = [_User() for _ in range(self.users)]
        self._trial_no = 0
        phys = self.world.physical
        self._statics = (phys.segs, phys.ring_xy, phys.ring_off, phys.n_static_rings)
        # every slot starts parked: a user's trial starts when they join
        starts = [self._park_trial(u) for u in range(self.users)]
        self.session = Session(self.sim, [starts])
        self.sim.live[:] = False
        self.session._results.clear()
        self.sim._place_users(self.sim._group_mask(0), set_old=True)
        # the compute time of the last steps (walker bench --rows live); bounded, so a room that
        # runs for hours does not grow
        self.step_s: deque[float] = deque(maxlen=STEP_TIMES_KEPT)
        if recorder is not None:
            recorder.open(self)

    def _park_trial(self, u: int):
        p = sample_point(self.world.physical, trial_streams(self.seed, u).physical,
                         clearance_m=self.world.user.radius_m)
        return start_trial(Pose(x_m=p[0], y_m=p[1], heading_rad=0.0),
                           Pose(x_m=0.0, y_m=0.0, heading_rad=0.0), path_index=u)

    # --- geometry of the room, for drawing ---------------------------------------------------
    def room(self) -> dict:
        """Both environments' rings (boundary first) for drawing."""
        def rings(env) -> list:
            off = env.ring_off
            return [env.ring_xy[off[k]:off[k + 1]].round(6).tolist()
                    for k in range(env.n_static_rings)]
        return {"physical": {"rings": rings(self.world.physical)},
                "virtual": {"rings": rings(self.world.virtual)},
                "user_radius_m": self.world.user.radius_m,
                "trigger_m": self.world.user.trigger_distance_m}

    # --- joining and leaving ---------------------------------------------------------------------
    def _legal(self, x: float, y: float) -> str:
        """Why (x, y) is no place for a user's centre in the physical room ('' if it is)."""
        segs, ring_xy, ring_off, n = self._statics
        if is_legal(x, y, ring_xy, ring_off, n):
            return ""
        from walker.geometry import point_in_ring
        if not point_in_ring(x, y, ring_xy, ring_off[0], ring_off[1]):
            return "outside the physical room"
        return "inside a physical obstacle"

    def join(self, msg: Join) -> dict:
        """User ``msg.user`` joins at their tracked pose: the ``welcome`` message. A user who
        disconnected less than ``linger_s`` ago resumes their trial."""
        u = msg.user
        if not 0 <= u < self.users:
            raise ProtocolError(f"join message: user {u} is not in this room (users 0.."
                                f"{self.users - 1})")
        st = self._users[u]
        if st.connected:
            raise ProtocolError(f"join message: user {u} is already connected")
        resumed = st.walking
        if not resumed:
            why = self._legal(msg.x_m, msg.y_m)
            if why:
                raise ProtocolError(f"join message: the pose ({msg.x_m:g}, {msg.y_m:g}) is {why}")
            phys = Pose(x_m=msg.x_m, y_m=msg.y_m, heading_rad=msg.heading_rad)
            virt = self._virtual_start(phys)
            self.start_user(u, phys, virt, self._trial_no)
            self._record("join", self.frame_no, u, phys, virt, self._trial_no)
            self._trial_no += 1
        st.connected = True
        st.disconnected_at = math.nan
        # a new connection: its sequence numbers and its clock start again
        st.last_seq, st.last_t_s, st.min_offset_s = -1, -math.inf, math.inf
        b = u
        return {"type": "welcome", "v": 1, "user": u, "resumed": resumed,
                "rate_hz": self.settings.rate_hz, "room": self.room(),
                "physical": pose_fields(*self.sim.phys[b]),
                "virtual": pose_fields(*self.sim.virt[b])}

    def _virtual_start(self, phys: Pose) -> Pose:
        """The virtual pose a joining user starts at: the same place if it is free in the
        virtual world, else a free point drawn from the room's seeded stream."""
        v = self.world.virtual
        r = self.world.user.trigger_distance_m
        from walker.geometry import clearance
        if (is_legal(phys.x_m, phys.y_m, v.ring_xy, v.ring_off, v.n_static_rings)
                and clearance(phys.x_m, phys.y_m, v.segs, v.n_static_segs) > r):
            return phys
        p = sample_point(v, trial_streams(self.seed, 1000 + self._trial_no).virtual,
                         clearance_m=r)
        return Pose(x_m=float(p[0]), y_m=float(p[1]), heading_rad=phys.heading_rad)

    def start_user(self, u: int, phys: Pose, virt: Pose, trial_no: int) -> None:
        """Start user u's trial at these poses (a join; also the replay's)."""
        self.session.start(u, start_trial(phys, virt, path_index=trial_no, user=u))
        st = self._users[u]
        st.walking = True
        st.applied = np.array([phys.x_m, phys.y_m, phys.heading_rad], dtype=float)
        st.last_seq, st.last_t_s, st.min_offset_s = -1, -math.inf, math.inf
        st.pending, st.hold, st.was_resetting = None, "", False
        st.trials += 1

    def disconnect(self, u: int) -> None:
        """User u's connection closed: their body stays for ``linger_s``, then leaves."""
        st = self._users[u]
        st.connected = False
        st.disconnected_at = self.clock()
        st.pending = None

    def leave(self, u: int) -> TrialResult | None:
        """User u leaves: their trial ends now (its result, also recorded)."""
        st = self._users[u]
        st.connected = False
        if not st.walking:
            return None
        return self.finish_user(u)

    def finish_user(self, u: int) -> TrialResult:
        st = self._users[u]
        st.walking = False
        st.pending = None
        result = self.session.finish(u)
        self.results.append(result)
        self._record("leave", self.frame_no, u, result)
        return result

    def expire(self) -> list[int]:
        """Users whose linger time is over leave the room; their numbers."""
        now = self.clock()
        gone = [u for u, st in enumerate(self._users)
                if st.walking and not st.connected
                and now - st.disconnected_at >= self.settings.linger_s]
        for u in gone:
            self.finish_user(u)
        return gone

    # --- poses -------------------------------------------------------------------------------------
    def submit(self, u: int, msg: PoseMessage) -> list[dict]:
        """User u's tracked pose arrives: what to answer at once (a pose that is out of order or
        stale, or an earlier pose this one replaces before the room stepped); the pose itself
        is answered by the next :meth:`step`."""
        st = self._users[u]
        if not st.connected:
            raise ProtocolError("pose message before join")
        now = self.clock()
        out: list[dict] = []
        if msg.seq <= st.last_seq:
            return [{"type": "error", "seq": msg.seq,
                     "reason": f"pose seq {msg.seq} is not after {st.last_seq}: out of order, "
                               "not applied"}]
        if msg.t_s <= st.last_t_s:
            return [{"type": "error", "seq": msg.seq,
                     "reason": f"pose t_s {msg.t_s!r} is not after {st.last_t_s!r}: out of "
                               "order, not applied"}]
        st.last_seq, st.last_t_s = msg.seq, msg.t_s
        offset = now - msg.t_s
        st.min_offset_s = min(st.min_offset_s, offset)
        lag = offset - st.min_offset_s
        if lag > self.settings.stale_s:
            out.append(self.answer(u, msg.seq, status="stale", stop=[
                f"stale pose: {lag * 1e3:.0f} ms old (limit {self.settings.stale_s * 1e3:.0f} "
                "ms), not applied; stop"]))
            return out
        if st.pending is not None:  # the wait counts from the first pose not yet answered
            out.append({"type": "skipped", "seq": st.pending.seq,
                        "reason": f"replaced by pose {msg.seq} before the room stepped"})
        else:
            st.pending_at = now
        st.pending = msg
        st.pending_notes = ([f"late pose: {lag * 1e3:.0f} ms (limit "
                             f"{self.settings.late_s * 1e3:.0f} ms)"]
                            if lag > self.settings.late_s else [])
        return out

    def due(self) -> bool:
        """Whether the room should step now: every connected user has a pose waiting, or the
        oldest waiting pose has waited a frame period."""
        waiting = [st for st in self._users if st.connected and st.walking]
        pending = [st.pending_at for st in waiting if st.pending is not None]
        if not pending:
            return False
        return (len(pending) == len(waiting)
                or self.clock() - min(pending) >= self.settings.period_s)

    def next_deadline(self) -> float | None:
        """When the room steps at the latest (clock seconds), if a pose waits."""
        pending = [st.pending_at for st in self._users if st.pending is not None]
        return min(pending) + self.settings.period_s if pending else None

    def _check(self, st: _User, p: PoseMessage) -> str:
        """Why pose p is not applied ('' if it is): lost tracking, or not a place to stand."""
        s = self.settings
        jump = math.hypot(p.x_m - st.applied[0], p.y_m - st.applied[1])
        if jump > s.max_jump_m:
            return (f"tracking jumped {jump:.2f} m (limit {s.max_jump_m:g} m): pose not applied; "
                    "stop, walk back or rejoin")
        turn = abs(math.remainder(p.heading_rad - st.applied[2], 2 * math.pi))
        if turn > math.radians(s.max_turn_deg):
            return (f"tracking turned {math.degrees(turn):.0f}° in one pose (limit "
                    f"{s.max_turn_deg:g}°): pose not applied; stop, turn back or rejoin")
        why = self._legal(p.x_m, p.y_m)
        if why:
            return f"the pose is {why}: not applied; stop and step back"
        return ""

    def step(self) -> dict[int, dict]:
        """One frame of the room: the waiting poses applied (or held, by the safety rules), the
        frame run, and the answer to each waiting pose, by user."""
        t0 = time.perf_counter()
        now = self.clock()
        sim = self.sim
        poses = sim.phys.copy()
        answered: dict[int, tuple[int, list, list]] = {}
        behind = self.settings.behind_frames * self.settings.period_s
        for u, st in enumerate(self._users):
            if not st.walking:
                continue
            p = st.pending
            if p is not None:
                stop, notes = [], list(st.pending_notes)
                why = self._check(st, p)
                if why:
                    stop.append(why)
                else:
                    st.applied = np.array([p.x_m, p.y_m, p.heading_rad])
                waited = now - st.pending_at
                if waited > behind:
                    stop.append(f"the server is behind: this pose waited {waited * 1e3:.0f} ms "
                                f"({self.settings.behind_frames} frames allowed); stop")
                st.hold = why
                answered[u] = (p.seq, stop, notes)
                st.pending = None
            poses[u] = st.applied
        if self.recorder is not None:
            self._record("frame", self.frame_no, poses, [u in answered for u in range(self.users)],
                                [answered[u][0] if u in answered else -1
                                 for u in range(self.users)])
        self.session.frame(physical_pose=poses)
        self.frame_no += 1
        snap = self._snapshot()
        answers = {u: self.answer(u, seq, stop=stop, notes=notes, snap=snap, stepped=True)
                   for u, (seq, stop, notes) in answered.items()}
        for u, st in enumerate(self._users):
            if st.walking:
                st.was_resetting = snap.resetting[u]
        self._record("decisions", self)
        self.step_s.append(time.perf_counter() - t0)
        return answers

    def _snapshot(self) -> _Snapshot:
        sim = self.sim
        moving = sim.s.dist
        return _Snapshot(
            phys=sim.phys.tolist(), virt=sim.virt.tolist(), g_rot=sim.g_rot.tolist(),
            g_trans=sim.g_trans.tolist(), g_curv=sim.g_curv.tolist(),
            resetting=(sim.mode == 1).tolist(), started=sim.start.tolist(),
            turn=(sim.turn_left[:, 0] * sim.turn_left[:, 1]).tolist(),
            gap=(np.minimum(moving[:, D_STATIC], moving[:, D_MOVING])
                 - self.world.user.radius_m).tolist(),
            contact=(sim.s.contact[:, C_BODY_STATIC] | sim.s.contact[:, C_BODY_MOVING]).tolist(),
            live=sim.live.tolist())

    def answer(self, u: int, seq: int, *, status: str = "ok", stop: list | None = None,
               notes: list | None = None, snap: _Snapshot | None = None,
               stepped: bool = False) -> dict:
        """The ``frame`` message for user u's pose ``seq`` (docs/live.md#answers); ``stepped``:
        the frame just run answers it (else the state as it is, for a pose not applied)."""
        st = self._users[u]
        z = self._snapshot() if snap is None else snap
        stop = list(stop or [])
        resetting = z.resetting[u]
        started = z.started[u] and stepped
        turn = z.turn[u] if (resetting or started) else 0.0
        if started:
            state = "start"
        elif resetting:
            state = "turning"
        elif st.was_resetting and stepped:
            state = "done"
        else:
            state = "none"
        gap = z.gap[u]
        warnings = []
        if z.contact[u]:
            warnings.append({"code": "contact", "gap_m": gap})
        elif gap < self.settings.warn_clearance_m:
            warnings.append({"code": "near_obstacle", "gap_m": gap})
        warnings += [{"code": "late", "detail": n} for n in (notes or [])]
        if self.recording_error:
            warnings.append({"code": "recording_stopped", "detail": self.recording_error})
        action = "stop" if stop else "reset" if state in ("start", "turning") else "go"
        px, py, ph = z.phys[u]
        vx, vy, vh = z.virt[u]
        return {
            "type": "frame", "seq": seq, "frame": self.frame_no, "status": status,
            "physical": {"x_m": px, "y_m": py, "heading_rad": ph},
            "virtual": {"x_m": vx, "y_m": vy, "heading_rad": vh},
            "gains": {"rotation": z.g_rot[u], "translation": z.g_trans[u],
                      "curvature_rad_per_s": z.g_curv[u]},
            "reset": {"state": state, "turn_left_rad": turn,
                      "target_heading_rad": math.remainder(ph + turn, 2 * math.pi)},
            "safety": {"action": action, "reasons": stop},
            "warnings": warnings,
            "others": [{"user": j, "x_m": p[0], "y_m": p[1], "heading_rad": p[2]}
                       for j, p in enumerate(z.phys) if j != u and z.live[j]],
        }

    def _record(self, what: str, *args) -> None:
        """Tell the recorder; a recording that fails (a full disk) stops, the room goes on, and
        every answer from then on says so (the rows written before are kept)."""
        if self.recorder is None:
            return
        try:
            getattr(self.recorder, what)(*args)
        except OSError as e:
            self.recording_error = (f"the recording stopped at frame {self.frame_no}: "
                                    f"{e.strerror or e}; the rows written before are kept")
            print(f"walker serve: {self.recording_error}", file=sys.stderr, flush=True)
            recorder, self.recorder = self.recorder, None
            if what != "close":
                try:
                    recorder.close()
                except OSError:
                    pass

    def connected(self, u: int) -> bool:
        return self._users[u].connected

    def close(self) -> list[TrialResult]:
        """End every trial still walking; every trial's result of the room."""
        for u, st in enumerate(self._users):
            if st.walking:
                self.finish_user(u)
        self._record("close")
        return self.results
