"""Collision tests for your own room, in a few lines (docs/tutorials/collision-tests.md).

Put a user at a chosen pose in the physical and the virtual world, drive them, and read back what
pymunk reported, with named fields:

>>> import walker.testing as wt
>>> room = wt.box_world(6.0, 6.0)                 # a 6 x 6 m room around the origin
>>> run = wt.walk(room, wt.forward(3.0), physical=(2.0, 0.0, 0.0))   # 1 m from the east wall
>>> run.resets[0].trigger, run.resets[0].frame
('wall 2 (3, -3)-(3, 3)', 7)
>>> wt.assert_no_contact(run)                     # the body never touched it (the buffer did)

* :func:`walk` runs one trial: the moves (:func:`forward`, :func:`turn`, :func:`turn_deg`,
  :func:`stand`, :func:`poses`, :func:`velocities`) make the *virtual* walk; with the default
  controller ``"none"`` (identity gains) the physical walk is the same motion from the physical
  pose. Other users (:class:`Person`) and moving obstacles on a track (:class:`Mover`) can share
  the room.
* :class:`Walked` holds the trial's :class:`~walker.TrialResult`, its resets (:class:`Reset`),
  every contact pymunk reported at a frame's end (:class:`Contact`) and the per-frame trace as a
  table (:data:`TRACE_COLUMNS`, a numpy structured array).
* :func:`assert_reset`, :func:`assert_no_reset` and :func:`assert_no_contact` fail with what
  touched what, where and when.

The trial runs in the frame-by-frame loop with tracing on, the same loop and the same contacts as
every other run (docs/model.md#contact-truth). With pytest, the ``walker`` plugin (installed with
walker) gives the fixtures ``walker_walk`` and ``walker_box`` (:mod:`walker.testing.plugin`).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from walker.simulation.frame import TRACE_COLUMNS
from walker.types import MovingObstacleSpec, Pose, UserSpec

__all__ = [
    "Move",
    "forward",
    "turn",
    "turn_deg",
    "stand",
    "poses",
    "velocities",
    "Person",
    "Mover",
    "Reset",
    "Contact",
    "Walked",
    "TRACE_COLUMNS",
    "box_world",
    "world_of",
    "walk",
    "assert_reset",
    "assert_no_reset",
    "assert_no_contact",
]

_INT_COLUMNS = {"frame", "mode"}
_BOOL_COLUMNS = {c for c in TRACE_COLUMNS if c.startswith("contact_")} | {"reset_started"}


# --- moves: the virtual walk, frame by frame ------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Move:
    """One piece of a walk; :meth:`entries` gives its virtual poses, one per frame, from a pose."""

    kind: str
    value: Any

    def entries(self, start: tuple[float, float, float], user: UserSpec) -> np.ndarray:
        """(frames, 3) virtual poses ``(x_m, y_m, heading_rad)`` after each frame, from ``start``."""
        x, y, h = start
        if self.kind == "forward":
            d = float(self.value)
            n = _frames(d, user.step_m)
            s = np.minimum(np.arange(1, n + 1) * user.step_m, d)
            return np.column_stack([x + s * math.cos(h), y + s * math.sin(h), np.full(n, h)])
        if self.kind == "turn":
            a = float(self.value)
            n = _frames(abs(a), user.turn_step_rad)
            s = math.copysign(1.0, a) * np.minimum(np.arange(1, n + 1) * user.turn_step_rad, abs(a))
            return np.column_stack([np.full(n, x), np.full(n, y), h + s])
        if self.kind == "stand":
            return np.tile([x, y, h], (int(self.value), 1))
        if self.kind == "poses":
            return np.array(self.value, dtype=np.float64)
        if self.kind == "velocities":
            v = np.array(self.value, dtype=np.float64) * user.timestep_s
            return np.array([x, y, h]) + np.cumsum(v, axis=0)
        raise ValueError(f"unknown move {self.kind!r}")


def _frames(amount: float, per_frame: float) -> int:
    """Frames to cover ``amount`` at ``per_frame`` each (the last one shorter)."""
    return max(0, math.ceil(amount / per_frame - 1e-9))


def _finite(name: str, value: float, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise TypeError(f"{name}: expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or (positive and value <= 0.0) or (not positive and value < 0.0):
        raise ValueError(f"{name}: expected a finite {'positive' if positive else 'non-negative'} "
                         f"number, got {value!r}")
    return value


def _rows(name: str, rows, width: int) -> tuple[tuple[float, ...], ...]:
    a = np.array(rows, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != width or len(a) == 0:
        raise ValueError(f"{name}: expected a non-empty list of {width} numbers per frame, "
                         f"got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name}: every number must be finite")
    return tuple(map(tuple, a.tolist()))


def forward(distance_m: float) -> Move:
    """Walk ``distance_m`` straight ahead at the user's walking speed."""
    return Move("forward", _finite("distance_m", distance_m))


def turn(angle_rad: float) -> Move:
    """Turn on the spot by ``angle_rad`` (counter-clockwise positive) at the user's turn speed."""
    a = float(angle_rad)
    if not math.isfinite(a):
        raise ValueError(f"angle_rad: expected a finite number, got {angle_rad!r}")
    return Move("turn", a)


def turn_deg(angle_deg: float) -> Move:
    """:func:`turn` in degrees."""
    return turn(math.radians(float(angle_deg)))


def stand(frames: int) -> Move:
    """Stand still for ``frames`` frames."""
    if isinstance(frames, bool) or not isinstance(frames, int | np.integer) or frames < 0:
        raise ValueError(f"frames: expected a non-negative integer, got {frames!r}")
    return Move("stand", int(frames))


def poses(virtual_poses: Iterable[Sequence[float]]) -> Move:
    """Follow these virtual poses ``(x_m, y_m, heading_rad)``, one per frame."""
    return Move("poses", _rows("poses", list(virtual_poses), 3))


def velocities(per_frame: Iterable[Sequence[float]]) -> Move:
    """Move with these virtual velocities ``(vx_mps, vy_mps, omega_rad_per_s)`` (world frame),
    one per frame."""
    return Move("velocities", _rows("velocities", list(per_frame), 3))


# --- who is in the room ---------------------------------------------------------------------------
PoseLike = Pose | Sequence[float]


def _pose(name: str, p: PoseLike) -> Pose:
    if isinstance(p, Pose):
        p = (p.x_m, p.y_m, p.heading_rad)
    vals = tuple(p)
    if len(vals) != 3:
        raise ValueError(f"{name}: expected (x_m, y_m, heading_rad), got {p!r}")
    x, y, h = (float(v) for v in vals)
    if not all(math.isfinite(v) for v in (x, y, h)):
        raise ValueError(f"{name}: expected finite numbers, got {p!r}")
    return Pose(x_m=x, y_m=y, heading_rad=h)


@dataclass(frozen=True, slots=True, kw_only=True)
class Person:
    """Another user of the trial: their own poses and walk, redirected by the same controller;
    in each user's physical world the others are bodies of the user's radius."""

    physical: PoseLike
    virtual: PoseLike | None = None
    """Default: the physical pose."""
    moves: Sequence[Move] = ()


@dataclass(frozen=True, slots=True, kw_only=True)
class Mover:
    """A moving obstacle on a track: ``track`` (one ``(x, y)`` centre per frame) or ``waypoints``
    walked at ``speed_mps``; after the last point it stands still (or starts over with ``loop``).
    In the physical room unless ``virtual`` is true. Like every physical moving obstacle, it
    pauses while the user resets (docs/model.md#moving-pause)."""

    radius_m: float = 0.3
    sides: int = 8
    track: Sequence[Sequence[float]] | None = None
    waypoints: Sequence[Sequence[float]] | None = None
    speed_mps: float = 1.0
    loop: bool = False
    name: str = ""
    virtual: bool = False

    def spec(self, user: UserSpec) -> MovingObstacleSpec:
        from walker.files.worldcheck import sample_polyline
        from walker.types import frozen_array

        _finite("radius_m", self.radius_m, positive=True)
        if isinstance(self.sides, bool) or not isinstance(self.sides, int) or not 3 <= self.sides <= 64:
            raise ValueError(f"sides: expected an integer from 3 to 64, got {self.sides!r}")
        if (self.track is None) == (self.waypoints is None):
            raise ValueError("a Mover needs one of track (a centre per frame) or waypoints")
        if self.track is not None:
            traj = np.array(_rows("track", self.track, 2))
        else:
            pts = np.array(_rows("waypoints", self.waypoints, 2))
            if len(pts) < 2:
                raise ValueError("waypoints: expected at least 2 points")
            step = _finite("speed_mps", self.speed_mps, positive=True) * user.timestep_s
            traj = sample_polyline(pts, step, bool(self.loop))
        return MovingObstacleSpec(radius_m=float(self.radius_m), sides=self.sides,
                                  motion="trajectory", trajectory=frozen_array(traj),
                                  loop=bool(self.loop), name=self.name)


# --- what came out ----------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class Reset:
    """A reset: when, where, against what, which way."""

    frame: int
    """The frame at whose end it started (a :attr:`Walked.trace` row's ``frame``)."""
    t_s: float
    physical_pose: Pose
    trigger: str
    """The nearest physical object, which the reset is counted against, in words
    (``"wall 2 (3, -3)-(3, 3)"``, ``"obstacle 'pillar'"``, ``"moving obstacle 1"``)."""
    trigger_kind: str
    """``"wall"``, ``"obstacle"``, ``"moving"`` or ``"user"``."""
    direction_rad: float
    """The physical direction the reset turns the user to face."""
    escaped: bool
    """The reset escape chose the direction (docs/model.md#escape)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Contact:
    """One of pymunk's contacts at a frame's end."""

    frame: int
    t_s: float
    space: str
    """``"physical"`` or ``"virtual"``."""
    shape: str
    """The user's shape that touched: ``"body"``, ``"buffer"`` or ``"centre"`` (the centre is
    inside a solid; then the body overlaps it too)."""
    obj: str
    """What was touched, in words (as :attr:`Reset.trigger`)."""
    kind: str
    """``"wall"``, ``"obstacle"``, ``"moving"``, ``"user"`` or ``"outside"`` (beyond the
    boundary)."""
    position: tuple[float, float]
    """The user's centre in that space."""

    @property
    def overlaps(self) -> bool:
        """The body itself overlaps the object (not only the buffer)."""
        return self.shape in ("body", "centre")


_KINDS = ("wall", "obstacle", "moving", "user")


@dataclass(frozen=True, slots=True, kw_only=True)
class Walked:
    """One user's trial, as :func:`walk` ran it."""

    trial: Any
    """The :class:`walker.TrialResult` (every ``trials.csv`` column)."""
    resets: tuple[Reset, ...]
    contacts: tuple[Contact, ...]
    trace: np.ndarray
    """Per-frame rows, a numpy structured array with the fields :data:`TRACE_COLUMNS`
    (``run.trace["phys_x"]``)."""
    world: Any
    """The :class:`walker.World` as it ran (movers added)."""
    physical_start: Pose
    virtual_start: Pose
    others: tuple[Walked, ...] = ()
    """The other users' trials (:class:`Person`), in the order given."""

    def contacts_with(self, *, space: str | None = None, shape: str | None = None,
                      kind: str | None = None, obj: str | None = None) -> tuple[Contact, ...]:
        """The contacts that match every filter given."""
        return tuple(c for c in self.contacts
                     if (space is None or c.space == space) and (shape is None or c.shape == shape)
                     and (kind is None or c.kind == kind) and (obj is None or c.obj == obj))

    def pose_at(self, frame: int) -> tuple[Pose, Pose]:
        """The physical and virtual poses at the end of ``frame``."""
        r = self.trace[int(frame)]
        return (Pose(x_m=float(r["phys_x"]), y_m=float(r["phys_y"]),
                     heading_rad=float(r["phys_heading_rad"])),
                Pose(x_m=float(r["virt_x"]), y_m=float(r["virt_y"]),
                     heading_rad=float(r["virt_heading_rad"])))

    def describe(self) -> str:
        """One paragraph: frames, resets and the first contacts, for failure messages."""
        t, a = self.trace, self.physical_start
        where = f"walked {len(t)} frames from physical ({a.x_m:.3f}, {a.y_m:.3f})"
        if len(t):
            where += f" to ({t[-1]['phys_x']:.3f}, {t[-1]['phys_y']:.3f})"
        parts = [where, f"{len(self.resets)} reset(s)"]
        parts += [_say_reset(r) for r in self.resets[:3]]
        touches = [c for c in self.contacts if c.space == "physical"]
        if touches:
            parts.append("first physical contact: " + _say_contact(touches[0]))
        if self.trial.status != "ok":
            parts.append(f"status {self.trial.status!r}")
        return "; ".join(parts)


def _say_reset(r: Reset) -> str:
    return (f"reset at frame {r.frame} (t = {r.t_s:.2f} s) at physical "
            f"({r.physical_pose.x_m:.3f}, {r.physical_pose.y_m:.3f}) against {r.trigger}, "
            f"turning to {math.degrees(r.direction_rad):.1f}°")


def _say_contact(c: Contact) -> str:
    return (f"the user's {c.shape} touched {c.obj} in the {c.space} world at frame {c.frame} "
            f"(t = {c.t_s:.2f} s), user at ({c.position[0]:.3f}, {c.position[1]:.3f})")


# --- worlds -----------------------------------------------------------------------------------------
def box_world(width_m: float, depth_m: float, *, obstacles: Sequence[Sequence[Sequence[float]]] = (),
              virtual_size_m: float = 1000.0, user: Mapping[str, float] | None = None,
              rules: Mapping[str, Any] | None = None) -> Any:
    """A ``width_m`` × ``depth_m`` physical room centred on the origin with these obstacle
    polygons, and an open virtual square of ``virtual_size_m`` around the origin (nothing to
    touch there). ``user`` and ``rules`` are the world file's ``user`` and ``simulation`` keys."""
    from walker.files.worldfile import load_world

    w = _finite("width_m", width_m, positive=True) / 2
    d = _finite("depth_m", depth_m, positive=True) / 2
    v = _finite("virtual_size_m", virtual_size_m, positive=True) / 2
    doc: dict[str, Any] = {
        "schema": 1, "name": f"box {width_m:g} x {depth_m:g}",
        "physical": {"boundary": [[-w, -d], [w, -d], [w, d], [-w, d]],
                     "obstacles": [[list(map(float, p)) for p in ring] for ring in obstacles]},
        "virtual": {"boundary": [[-v, -v], [v, -v], [v, v], [-v, v]]},
    }
    if user:
        doc["user"] = dict(user)
    if rules:
        doc["simulation"] = dict(rules)
    return load_world(doc)


def world_of(source: Any) -> Any:
    """A :class:`walker.World` from a World, a mapping (a world file's content), a world file, or
    the name of a bundled world (``"exp1"``)."""
    from walker.files.worldfile import bundled_world, bundled_worlds, load_world
    from walker.world import World

    if isinstance(source, World):
        return source
    if isinstance(source, Mapping):
        return load_world(source)
    if isinstance(source, str) and source in bundled_worlds() and not os.path.exists(source):
        return load_world(bundled_world(source))
    return load_world(source)


# --- running -----------------------------------------------------------------------------------------
def walk(
    world: Any,
    *moves: Move,
    physical: PoseLike,
    virtual: PoseLike | None = None,
    controller: Any = "none",
    params: Mapping[str, Any] | None = None,
    reset: Any = None,
    reset_params: Mapping[str, Any] | None = None,
    others: Sequence[Person] = (),
    movers: Sequence[Mover] = (),
    seed: int = 0,
) -> Walked:
    """Walk ``moves`` from ``physical`` (and ``virtual``, default the same pose) in ``world``.

    ``controller`` is a registered name (``"none"``: identity gains; ``"s2c"``, ``"vispoly"``,
    ...), an import path, a controller class or instance; ``params``, ``reset`` and
    ``reset_params`` as for :func:`walker.simulate`. The trial ends when every user has walked
    their moves. ``seed`` seeds the controllers' and policies' own randomness.
    """
    from walker.simulation.sim import BatchSimulation, SimOptions

    w = world_of(world)
    if not moves and not others:
        raise ValueError("walk: give at least one move (forward, turn, stand, poses, velocities)")
    users = [Person(physical=physical, virtual=virtual, moves=moves), *others]
    for i, p in enumerate(others):
        if not isinstance(p, Person):
            raise TypeError(f"others[{i}]: expected a walker.testing.Person, got {p!r}")
    for i, m in enumerate(movers):
        if not isinstance(m, Mover):
            raise TypeError(f"movers[{i}]: expected a walker.testing.Mover, got {m!r}")
    if any(m.motion == "orca" for m in w.virtual.moving_obstacles):
        raise ValueError(f"world {w.label!r}: its virtual moving obstacles are moved by the orca "
                         "path model, which walks paths of its own; walker.testing drives the "
                         "user itself: give those obstacles tracks (walker.testing.Mover(..., "
                         "virtual=True)) in a world without motion: orca")
    w = _with_movers(w, movers)
    if len(users) != w.user.count:
        w = dataclasses.replace(w, user=dataclasses.replace(w.user, count=len(users)))
    group = [_trial_path(w, u, i) for i, u in enumerate(users)]
    ctrl, policy = _plugins(w, controller, params, reset, reset_params)
    sim = BatchSimulation(w, ctrl, policy, seed=seed, n_slots=1,
                          options=SimOptions(trace=True, fused=False))
    results = list(sim.run_trials([group if len(group) > 1 else group[0]]))
    walked = [_walked(sim, r, group[r.user]) for r in sorted(results, key=lambda r: r.user)]
    return dataclasses.replace(walked[0], others=tuple(walked[1:]))


def _with_movers(w, movers: Sequence[Mover]):
    from walker.world import Environment

    if not movers:
        return w
    envs = {"physical": w.physical, "virtual": w.virtual}
    for space in envs:
        add = tuple(m.spec(w.user) for m in movers if m.virtual == (space == "virtual"))
        if add:
            env = envs[space]
            envs[space] = Environment(dataclasses.replace(
                env.spec, moving_obstacles=env.spec.moving_obstacles + add))
    return dataclasses.replace(w, **envs)


def _trial_path(w, person: Person, user: int):
    from walker.paths import TrialPath

    ps = _pose("physical" if user == 0 else f"others[{user - 1}].physical", person.physical)
    vs = ps if person.virtual is None else _pose("virtual", person.virtual)
    start = (vs.x_m, vs.y_m, vs.heading_rad)
    parts = []
    for k, m in enumerate(person.moves):
        if not isinstance(m, Move):
            raise TypeError(f"move {k}: expected a walker.testing move (forward, turn, ...), "
                            f"got {m!r}")
        e = m.entries(start, w.user)
        if len(e):
            parts.append(e)
            start = tuple(e[-1])
    if not parts:
        raise ValueError(f"user {user}: the moves make no frame (e.g. forward(0))")
    entries = np.ascontiguousarray(np.vstack(parts))
    return TrialPath(path_index=0, physical_start=ps, virtual_start=vs, entries=entries, user=user)


def _plugins(w, controller, params, reset, reset_params):
    """The controller and reset policy: names as a world file's settings resolve them
    (:meth:`walker.ControllerSpec.build`), classes and instances as given."""
    from walker.controllers import BaseController
    from walker.resets import ResetPolicy, make_reset_policy
    from walker.simulation.experiment import ControllerSpec

    named_reset = reset if isinstance(reset, str) else None
    if isinstance(controller, str):
        spec = ControllerSpec(name=controller, params=tuple((params or {}).items()),
                              reset=named_reset, reset_params=tuple((reset_params or {}).items()))
        ctrl, policy = spec.build(w)
    elif isinstance(controller, BaseController) and not params:
        ctrl = controller
        policy = make_reset_policy(named_reset or ctrl.default_reset, **dict(reset_params or {}))
    elif isinstance(controller, type) and issubclass(controller, BaseController):
        ctrl = controller(**dict(params or {}))
        policy = make_reset_policy(named_reset or ctrl.default_reset, **dict(reset_params or {}))
    else:
        raise TypeError(f"controller: expected a name, a BaseController subclass or an instance "
                        f"(with its own parameters), got {controller!r}")
    if isinstance(reset, ResetPolicy):
        policy = reset
    elif isinstance(reset, type) and issubclass(reset, ResetPolicy):
        policy = reset(**dict(reset_params or {}))
    elif reset is not None and named_reset is None:
        raise TypeError(f"reset: expected a name, a ResetPolicy subclass or instance, got {reset!r}")
    return ctrl, policy


def _kind(env, obj: int) -> str:
    return "outside" if obj < 0 else _KINDS[int(env.obj_kind[obj])]


def _walked(sim, r, path) -> Walked:
    dt = sim.dt
    table = np.empty(len(r.trace), dtype=[
        (c, np.int64 if c in _INT_COLUMNS else np.bool_ if c in _BOOL_COLUMNS else np.float64)
        for c in TRACE_COLUMNS])
    for i, c in enumerate(TRACE_COLUMNS):
        table[c] = r.trace[:, i]
    phys, virt = sim.world.physical, sim.world.virtual
    resets = tuple(Reset(frame=e.frame, t_s=e.frame * dt, physical_pose=e.physical_pose,
                         trigger=phys.describe_object(e.trigger),
                         trigger_kind=_kind(phys, e.trigger), direction_rad=e.direction_rad,
                         escaped=e.escaped)
                   for e in r.reset_events)
    contacts = []
    for e in r.contact_events:
        env, (x, y) = ((phys, ("phys_x", "phys_y")) if e.space == "physical"
                       else (virt, ("virt_x", "virt_y")))
        row = table[e.frame]
        contacts.append(Contact(frame=e.frame, t_s=e.frame * dt, space=e.space, shape=e.shape,
                                obj=env.describe_object(e.obj), kind=_kind(env, e.obj),
                                position=(float(row[x]), float(row[y]))))
    return Walked(trial=dataclasses.replace(r, trace=None), resets=resets,
                  contacts=tuple(contacts), trace=table, world=sim.world,
                  physical_start=path.physical_start, virtual_start=path.virtual_start)


# --- assertions ------------------------------------------------------------------------------------
def assert_reset(run: Walked, *, within_frames: int | None = None, against: str | None = None,
                 kind: str | None = None) -> Reset:
    """The user is reset (within ``within_frames`` frames of the start, against the object named
    ``against`` or of ``kind``); the first such reset."""
    for r in run.resets:
        if (against is None or r.trigger == against) and (kind is None or r.trigger_kind == kind):
            if within_frames is not None and r.frame >= within_frames:
                raise AssertionError(f"expected a reset within {within_frames} frames; the first "
                                     f"came later: {_say_reset(r)}. The run: {run.describe()}")
            return r
    what = " ".join(filter(None, ["a reset", within_frames is not None
                                  and f"within {within_frames} frames", against
                                  and f"against {against}", kind and f"against a {kind}"]))
    raise AssertionError(f"expected {what}; none came. The run: {run.describe()}")


def assert_no_reset(run: Walked) -> None:
    """The user is never reset."""
    if run.resets:
        more = f" (and {len(run.resets) - 1} more)" if len(run.resets) > 1 else ""
        raise AssertionError(f"expected no reset; {_say_reset(run.resets[0])}{more}. "
                             f"The run: {run.describe()}")


def assert_no_contact(run: Walked, *, space: str = "physical", shape: str | None = "overlap",
                      kind: str | None = None, obj: str | None = None) -> None:
    """Nothing of ``kind`` (or the object named ``obj``) touches the user's body in ``space``
    (``shape="overlap"``: the body itself, or its centre inside a solid; ``"buffer"``: the buffer
    too; ``None``: any shape)."""
    found = [c for c in run.contacts_with(space=space, kind=kind, obj=obj)
             if shape is None or (c.overlaps if shape == "overlap" else c.shape == shape)]
    if found:
        frames = sorted({c.frame for c in found})
        raise AssertionError(f"expected no contact; {_say_contact(found[0])} ({len(frames)} "
                             f"frame(s) in contact, frames {frames[0]}..{frames[-1]}). "
                             f"The run: {run.describe()}")
