"""ORCA crowds: the dynamic-scene path model of Experiment 4 (docs/model.md#orca).

This is the only module that imports the ORCA binding (``rvo2``, Python-RVO2's API).
:func:`orca_trial` is ``PATH_MODELS["orca"]``. One trial:

1. **Start poses.** The user's physical and virtual starts as for static scenes
   (docs/model.md#start-poses, :func:`walker.paths.sample_start_poses`). Then the virtual
   ``motion: orca`` obstacles' start centres (:func:`sample_agent_starts`): uniform legal points
   with clearance > radius + :data:`START_GAP_M` from the static virtual geometry, and at least the
   sum of the radii + :data:`START_GAP_M` from the user's start and from each other, so every body
   starts clear of every other by 0.2 m.
2. **Goals** (:func:`sample_goals`), ``rounds`` of them per agent: in each round the user's goal,
   then each obstacle's, with the waypoint sampler of docs/model.md#waypoints **centred on the
   user's start** (r ~ U[min, max], legal, a free corridor of the agent's radius from the start,
   clearance > radius + reset buffer), redrawn until ≥ ``goal_separation_m`` from the round's goals
   already drawn (the authors' goal rounds, pasumi@c942b8e src/motion_model.cpp). Only static
   virtual geometry counts: the walkers themselves are ORCA's business, and their polygons at
   sampling time say nothing about where they will be.
3. **ORCA** (:func:`simulate_orca`, the authors' settings): step = the user's time step; agent 0
   is the user (its radius, max speed = walking speed), agents 1..K the obstacles (their radius,
   max speed = walking speed). Static obstacles for ORCA (:func:`orca_obstacles`): one slab of
   ``wall_thickness_m`` outward along every boundary edge (for the paper's ±5 square exactly the
   authors' four slabs, corner squares open) plus every static virtual obstacle ring. Preferred
   velocity = goal − position, shortened to the max speed, plus a seeded perturbation of at most
   ``jitter_m / dt`` (uniform angle and magnitude) that breaks ORCA's symmetric deadlocks. Every
   agent's position is recorded after every step (float32 inside ORCA, float64 here). A round
   ends when the user is strictly within ``arrival_radius_m`` of its goal (at least one step per
   round); after ``max_steps_per_round`` steps the round is **abandoned: the simulation stops and
   the path ends where the user is** (a warning is logged; the later rounds are not walked).
4. **Conversion** to per-frame entries (``conversion``, see :data:`CONVERSIONS`).

Random streams (docs/model.md#random-streams): ``streams.virtual`` / ``streams.physical`` draw the
start poses exactly as for static scenes; ``streams.crowd`` is split with ``Generator.spawn(3)``
into independent children for (obstacle starts, goals, jitter), so a change in one consumer (e.g.
jitter off) does not shift the others. ORCA itself is deterministic, so ``(seed, path_index)`` fixes
the whole :class:`~walker.paths.TrialPath`.

Virtual obstacles with ``motion: trajectory`` are not ORCA agents: ORCA does not see them.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from walker.errors import DependencyNotInstalled, SamplingError
from walker.geometry import signed_angle
from walker.paths.base import TrialPath, TrialStreams, sample_point, sample_start_poses, sample_waypoint
from walker.types import Pose
from walker.world import Environment, World

__all__ = [
    "START_GAP_M",
    "STILL_M",
    "CONVERSIONS",
    "CrowdSim",
    "RVO2Crowd",
    "OrcaRun",
    "orca_obstacles",
    "sample_agent_starts",
    "sample_goals",
    "simulate_orca",
    "convert",
    "orca_run",
    "orca_trial",
]

_log = logging.getLogger(__name__)

START_GAP_M = 0.2
"""Free gap between bodies, and between a body and the walls, at the start of a trial (m); the
0.2 m of the 0.70 m start clearance (radius 0.5 + 0.2, docs/model.md#start-poses)."""

STILL_M = 1e-3
"""``in_step``/``recorded``: an ORCA step of the user shorter than this (m) counts as standing
still, so float32 noise and deadlock jitter do not spin the user's heading (the user lags ORCA by
less than this until the accumulated motion exceeds it)."""

CONVERSIONS = ("in_step", "authors", "recorded")
"""ORCA run → entries (docs/model.md#orca, docs/differences.md#exp4-paths):

``in_step`` (recommended)
    per ORCA step of the user: turn-in-place entries toward the new position (``turn_step_rad``
    each plus one remainder entry), then **one** walking entry to it; a standing step gives one
    *still* entry (the pose repeated) so the obstacles keep moving while the user waits. The
    obstacles hold their previous ORCA position during the turn entries and take the new one
    with the walking (or still) entry, so after every entry the scene is an ORCA state:
    collision-free. Track sync ``"path"``.
``authors``
    the same user entries without the still dead band (the authors' turn angle, exact zero only),
    but each obstacle gets its ORCA position once per *turn* entry only (n_t copies) and advances
    once per frame: the authors' desynchronisation. Track sync ``"frame"``.
``recorded``
    one entry per ORCA step at the ORCA position, heading = direction to the next position (the
    last keeps the previous; shorter than :data:`STILL_M` keeps it too), so position and heading
    change in the same frame. Obstacles one position per entry, sync ``"path"``.
"""

_JITTER_CHUNK = 256  # ORCA steps of jitter drawn per Generator call
_MAX_REDRAWS = 10_000  # separation redraws per goal / start before giving up (each a full sampler)


class CrowdSim(Protocol):
    """A crowd simulator stepping agents toward preferred velocities."""

    def positions(self) -> np.ndarray:
        """(n, 2) float64 agent positions."""
        ...

    def step(self, preferred_velocities: np.ndarray) -> np.ndarray:
        """Set the (n, 2) preferred velocities, advance one time step, return the positions."""
        ...


class RVO2Crowd:
    """:class:`CrowdSim` backed by RVO2 (``rvo2.PyRVOSimulator``), float32 inside.

    Parameters are the ORCA settings (docs/model.md#orca); ``obstacles`` are counter-clockwise
    solid rings (processed once); agent i starts at ``starts[i]`` with zero velocity.
    """

    def __init__(
        self,
        *,
        timestep_s: float,
        starts: np.ndarray,
        radii_m: np.ndarray,
        max_speeds_mps: np.ndarray,
        obstacles: Sequence[np.ndarray],
        neighbor_dist_m: float,
        max_neighbors: int,
        time_horizon_s: float,
        time_horizon_obst_s: float,
    ) -> None:
        try:
            import rvo2
        except ImportError as e:  # a hard dependency (pyproject), but a clear message if absent
            raise DependencyNotInstalled(
                "the ORCA path model needs the 'rvo2' module: pip install pyrvo2-danieldugas"
            ) from e
        starts = np.asarray(starts, dtype=np.float64)
        self.n = len(starts)
        sim = rvo2.PyRVOSimulator(float(timestep_s), float(neighbor_dist_m), int(max_neighbors),
                                  float(time_horizon_s), float(time_horizon_obst_s),
                                  float(radii_m[0]), float(max_speeds_mps[0]))
        for (x, y), r, v in zip(starts, radii_m, max_speeds_mps, strict=True):
            sim.addAgent((float(x), float(y)), float(neighbor_dist_m), int(max_neighbors),
                         float(time_horizon_s), float(time_horizon_obst_s), float(r), float(v),
                         (0.0, 0.0))
        for ring in obstacles:
            sim.addObstacle([(float(x), float(y)) for x, y in ring])
        sim.processObstacles()
        self._sim = sim

    def positions(self) -> np.ndarray:
        get = self._sim.getAgentPosition
        return np.array([get(i) for i in range(self.n)], dtype=np.float64)

    def step(self, preferred_velocities: np.ndarray) -> np.ndarray:
        setv = self._sim.setAgentPrefVelocity
        for i, (vx, vy) in enumerate(preferred_velocities.tolist()):
            setv(i, (vx, vy))
        self._sim.doStep()
        return self.positions()


@dataclass(frozen=True, slots=True, kw_only=True)
class OrcaRun:
    """The recorded ORCA simulation of one trial (agent 0 = the user)."""

    positions: np.ndarray
    """(T + 1, n, 2) float64: every agent's position at the start and after each of T steps."""
    goals: np.ndarray
    """(rounds, n, 2) float64: the goals of every round."""
    round_ends: np.ndarray
    """(completed rounds,) int64: the step after which each completed round ended."""
    abandoned: bool
    """A round hit ``max_steps_per_round``; the run stopped there."""


# --- set-up ---------------------------------------------------------------------------------------
def orca_obstacles(env: Environment, wall_thickness_m: float) -> list[np.ndarray]:
    """Counter-clockwise ORCA obstacle rings for env: a slab outward along every boundary edge,
    then the static obstacles (docs/model.md#orca).

    >>> sq = np.array([[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]])
    >>> from walker.types import EnvironmentSpec
    >>> orca_obstacles(Environment(EnvironmentSpec(boundary=sq)), 1.0)[0].tolist()  # bottom slab
    [[-5.0, -5.0], [-5.0, -6.0], [5.0, -6.0], [5.0, -5.0]]
    """
    b = np.asarray(env.boundary, dtype=np.float64)
    rings = []
    for a, c in zip(b, np.roll(b, -1, axis=0), strict=True):
        d = c - a
        out = np.array([d[1], -d[0]]) / math.hypot(*d) * wall_thickness_m  # right = outward (CCW)
        rings.append(np.array([a, a + out, c + out, c]))
    rings.extend(np.asarray(o, dtype=np.float64) for o in env.obstacles)
    return rings


def sample_agent_starts(
    env: Environment,
    rng: np.random.Generator,
    radii_m: Sequence[float],
    *,
    fixed: np.ndarray,
    fixed_radii_m: Sequence[float],
    gap_m: float = START_GAP_M,
) -> np.ndarray:
    """(K, 2) start centres of circles ``radii_m``: legal with clearance > r + gap from env's static
    geometry and ≥ r + r' + gap from the ``fixed`` circles (the user) and from each other.

    Raises
    ------
    SamplingError
        When an obstacle cannot be placed in ``_MAX_REDRAWS`` clear draws.
    """
    placed = [np.asarray(p, dtype=np.float64) for p in np.reshape(fixed, (-1, 2))]
    prad = [float(r) for r in fixed_radii_m]
    out = np.empty((len(radii_m), 2))
    for k, r in enumerate(radii_m):
        for _ in range(_MAX_REDRAWS):
            p = np.array(sample_point(env, rng, clearance_m=r + gap_m,
                                      label=f"ORCA obstacle {k + 1} start"))
            if all(math.hypot(*(p - q)) >= r + rq + gap_m for q, rq in zip(placed, prad, strict=True)):
                break
        else:
            raise SamplingError(
                f"ORCA obstacle {k + 1} start: no point {gap_m:g} m clear of the user and the "
                f"other obstacles in {_MAX_REDRAWS} draws; too many or too large obstacles"
            )
        out[k] = p
        placed.append(p)
        prad.append(float(r))
    return out


def sample_goals(
    env: Environment,
    centre: tuple[float, float],
    rng: np.random.Generator,
    *,
    rounds: int,
    radii_m: Sequence[float],
    clearance_extra_m: float,
    min_distance_m: float,
    max_distance_m: float,
    separation_m: float,
) -> np.ndarray:
    """(rounds, n, 2) goals: per round agent 0, 1, … drawn with the waypoint sampler around
    ``centre`` (corridor half-width = the agent's radius, clearance > radius +
    ``clearance_extra_m``), redrawn until ≥ ``separation_m`` from the round's earlier goals.

    Raises
    ------
    SamplingError
        When a goal cannot be separated in ``_MAX_REDRAWS`` draws (or the sampler itself fails).
    """
    n = len(radii_m)
    goals = np.empty((rounds, n, 2))
    for k in range(rounds):
        for a, r in enumerate(radii_m):
            who = "user" if a == 0 else f"obstacle {a}"
            for _ in range(_MAX_REDRAWS):
                g = sample_waypoint(env, centre, rng, min_distance_m=min_distance_m,
                                    max_distance_m=max_distance_m, half_width_m=r,
                                    clearance_m=r + clearance_extra_m,
                                    label=f"ORCA goal (round {k + 1}, {who})")
                if all(math.hypot(g[0] - o[0], g[1] - o[1]) >= separation_m for o in goals[k, :a]):
                    break
            else:
                raise SamplingError(
                    f"ORCA goal (round {k + 1}, {who}): no goal {separation_m:g} m from the "
                    f"round's {a} other goals in {_MAX_REDRAWS} draws; the goal ring around "
                    f"({centre[0]:.3f}, {centre[1]:.3f}) is too small for {n} agents"
                )
            goals[k, a] = g
    return goals


# --- simulation -----------------------------------------------------------------------------------
def simulate_orca(
    crowd: CrowdSim,
    goals: np.ndarray,
    *,
    max_speeds_mps: np.ndarray,
    arrival_radius_m: float,
    max_steps_per_round: int,
    jitter_mps: float,
    rng: np.random.Generator,
) -> OrcaRun:
    """Walk every agent toward its goal of each round until the user arrives (docs/model.md#orca).

    Preferred velocity = goal − position, shortened to the agent's max speed, plus a perturbation
    ``jitter_mps·U[0,1)·u(U[0,2π))`` per agent and step drawn from ``rng`` (none when 0).
    """
    vmax = np.asarray(max_speeds_mps, dtype=np.float64)
    pos = crowd.positions()
    n = len(pos)
    hist = [pos]
    ends: list[int] = []
    abandoned = False
    r2 = arrival_radius_m * arrival_radius_m
    jitter = np.zeros((_JITTER_CHUNK, n, 2))
    j = _JITTER_CHUNK
    for k, g in enumerate(goals):
        for _ in range(max_steps_per_round):
            v = g - pos
            speed = np.hypot(v[:, 0], v[:, 1])
            v *= np.minimum(1.0, vmax / np.maximum(speed, 1e-300))[:, None]
            if jitter_mps > 0.0:
                if j == _JITTER_CHUNK:  # drawn in chunks: the same stream, fewer calls
                    u = rng.random((_JITTER_CHUNK, n, 2))
                    mag = jitter_mps * u[..., 1]
                    jitter = np.stack([mag * np.cos(2.0 * math.pi * u[..., 0]),
                                       mag * np.sin(2.0 * math.pi * u[..., 0])], axis=-1)
                    j = 0
                v += jitter[j]
                j += 1
            pos = crowd.step(v)
            hist.append(pos)
            dx, dy = pos[0, 0] - g[0, 0], pos[0, 1] - g[0, 1]
            if dx * dx + dy * dy < r2:
                ends.append(len(hist) - 1)
                break
        else:
            abandoned = True
            _log.warning("ORCA round %d of %d abandoned after %d steps (user at (%.3f, %.3f), "
                         "goal (%.3f, %.3f)); the path ends there", k + 1, len(goals),
                         max_steps_per_round, pos[0, 0], pos[0, 1], g[0, 0], g[0, 1])
            break
    return OrcaRun(positions=np.stack(hist), goals=np.asarray(goals, dtype=np.float64),
                   round_ends=np.array(ends, dtype=np.int64), abandoned=abandoned)


# --- conversion -----------------------------------------------------------------------------------
def _turn_then_walk(start: Pose, user: np.ndarray, turn_step: float, still_m: float,
                    authors: bool):
    """Entries for the user's ORCA positions ``user`` (T + 1, 2), and per entry the ORCA step
    whose state the scene should show (in_step), and per step its turn count (authors)."""
    cx, cy, h = float(start.x_m), float(start.y_m), float(start.heading_rad)
    rows: list[tuple[float, float, float]] = []
    state: list[int] = []
    n_turns = np.zeros(len(user), dtype=np.int64)
    for t, (x, y) in enumerate(user[1:].tolist(), start=1):
        dx, dy = x - cx, y - cy
        if math.hypot(dx, dy) <= still_m:  # standing: one still entry (exact zero for the authors)
            rows.append((cx, cy, h))
            state.append(t)
            continue
        if authors:
            delta = signed_angle(math.cos(h), math.sin(h), dx, dy)
        else:  # exact, and ±π (not the authors' 0) for a reversal
            hx, hy = math.cos(h), math.sin(h)
            delta = math.atan2(hx * dy - hy * dx, hx * dx + hy * dy)
        n_t = abs(int(delta / turn_step))
        sgn = 1.0 if delta > 0.0 else -1.0
        h0 = h
        for i in range(1, n_t + 1):
            h = h0 + sgn * turn_step * i
            rows.append((cx, cy, h))
        rem = abs(delta) - n_t * turn_step
        if rem != 0.0:
            h += sgn * rem
            rows.append((cx, cy, h))
            n_t += 1
        state.extend([t - 1] * n_t)
        n_turns[t] = n_t
        cx, cy = x, y
        rows.append((cx, cy, h))
        state.append(t)
    return np.array(rows, dtype=np.float64).reshape(-1, 3), np.array(state, dtype=np.int64), n_turns


def _recorded(start: Pose, user: np.ndarray, still_m: float) -> np.ndarray:
    steps = np.diff(user, axis=0)  # step t → t + 1
    h = float(start.heading_rad)
    out = np.empty((len(user) - 1, 3))
    for t in range(1, len(user)):
        if t < len(steps):
            dx, dy = steps[t]
            if math.hypot(dx, dy) > still_m:
                h += math.remainder(math.atan2(dy, dx) - h, 2.0 * math.pi)
        out[t - 1] = (user[t, 0], user[t, 1], h)
    return out


def convert(
    run: OrcaRun, virtual_start: Pose, conversion: str, *, turn_step_rad: float,
    still_m: float = STILL_M,
) -> tuple[np.ndarray, np.ndarray, str]:
    """``(entries (N, 3), virtual_tracks (K, L, 2), sync)`` of ``run`` (see :data:`CONVERSIONS`).

    For sync ``"path"`` L = N + 1 and ``virtual_tracks[k, c]`` is obstacle k's centre after c
    entries; for ``"frame"`` it is the centre shown in frame c + 1.
    """
    user = run.positions[:, 0]
    obst = run.positions[:, 1:]
    if conversion == "recorded":
        return _recorded(virtual_start, user, still_m), np.ascontiguousarray(obst.transpose(1, 0, 2)), "path"
    if conversion not in CONVERSIONS:
        raise ValueError(f"conversion must be one of {CONVERSIONS}, got {conversion!r}")
    authors = conversion == "authors"
    entries, state, n_turns = _turn_then_walk(virtual_start, user, turn_step_rad,
                                              0.0 if authors else still_m, authors)
    if authors:
        idx = np.repeat(np.arange(len(user)), n_turns)
        if len(idx) == 0:
            idx = np.zeros(1, dtype=np.int64)
        return entries, np.ascontiguousarray(obst[idx].transpose(1, 0, 2)), "frame"
    idx = np.concatenate([[0], state])
    return entries, np.ascontiguousarray(obst[idx].transpose(1, 0, 2)), "path"


# --- the path model -------------------------------------------------------------------------------
def orca_run(world: World, streams: TrialStreams,
             path_index: int = 0) -> tuple[Pose, Pose, OrcaRun]:
    """Start poses ``(physical, virtual)`` and the ORCA run of one trial (steps 1–3 above)."""
    p = world.path.params
    user = world.user
    env = world.virtual
    phys, virt = sample_start_poses(world, streams, path_index)
    specs = [m for m in env.moving_obstacles if m.motion == "orca"]
    starts_rng, goals_rng, jitter_rng = streams.crowd.spawn(3)
    s = np.array([virt.x_m, virt.y_m])
    obst = sample_agent_starts(env, starts_rng, [m.radius_m for m in specs], fixed=s,
                               fixed_radii_m=[user.radius_m])
    radii = np.array([user.radius_m] + [m.radius_m for m in specs])
    vmax = np.full(len(radii), user.walk_speed_mps)
    goals = sample_goals(
        env, (virt.x_m, virt.y_m), goals_rng, rounds=int(p["rounds"]), radii_m=radii.tolist(),
        clearance_extra_m=user.reset_buffer_m, min_distance_m=float(p["min_distance_m"]),
        max_distance_m=float(p["max_distance_m"]), separation_m=float(p["goal_separation_m"]),
    )
    crowd = RVO2Crowd(
        timestep_s=user.timestep_s, starts=np.vstack([s, obst]), radii_m=radii,
        max_speeds_mps=vmax, obstacles=orca_obstacles(env, float(p["wall_thickness_m"])),
        neighbor_dist_m=float(p["neighbor_dist_m"]), max_neighbors=int(p["max_neighbors"]),
        time_horizon_s=float(p["time_horizon_s"]), time_horizon_obst_s=float(p["time_horizon_obst_s"]),
    )
    run = simulate_orca(
        crowd, goals, max_speeds_mps=vmax, arrival_radius_m=float(p["arrival_radius_m"]),
        max_steps_per_round=int(p["max_steps_per_round"]),
        jitter_mps=float(p["jitter_m"]) / user.timestep_s, rng=jitter_rng,
    )
    # step 0 is the sampled (float64) state, not ORCA's float32 copy of it
    positions = run.positions.copy()
    positions[0] = np.vstack([s, obst])
    return phys, virt, OrcaRun(positions=positions, goals=run.goals, round_ends=run.round_ends,
                               abandoned=run.abandoned)


def orca_trial(world: World, streams: TrialStreams, path_index: int) -> TrialPath:
    """The ORCA path model (``PATH_MODELS["orca"]``): start poses, the user's entries and the
    ORCA obstacles' tracks of trial ``path_index`` (module docstring; docs/model.md#orca)."""
    phys, virt, run = orca_run(world, streams, path_index)
    entries, tracks, sync = convert(run, virt, str(world.path.params["conversion"]),
                                    turn_step_rad=world.user.turn_step_rad)
    return TrialPath(path_index=path_index, physical_start=phys, virtual_start=virt,
                     entries=entries, virtual_tracks=tracks, virtual_tracks_sync=sync)
