"""What every path model shares: a trial's random streams, start poses, rejection samplers and the
turn-then-walk expansion of waypoints (docs/model.md#paths).

A path is an array of per-frame *entries* ``(x_m, y_m, heading_rad)``; the heading is unwrapped
(it accumulates past ±π). Each accepted normal frame of the simulation consumes one entry. Path
models are registered by name in :data:`PATH_MODELS`; each is ``generate(world, rng, start) ->
TrialPath``.

Randomness: every function takes an explicit ``numpy.random.Generator``; :func:`trial_streams`
derives the independent streams of one trial from ``(seed, path_index)`` so that path k is the same
for every controller and every run with that seed (docs/model.md#random-streams).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from walker.defaults import MAX_SAMPLING_TRIES
from walker.errors import SamplingError
from walker.geometry import clearance, is_legal, segments_intersect, signed_angle
from walker.types import Pose
from walker.world import Environment, World

__all__ = [
    "TrialPath",
    "TrialStreams",
    "trial_streams",
    "sample_point",
    "sample_start_poses",
    "sample_waypoint",
    "expand_waypoints",
]


@dataclass(frozen=True, slots=True, kw_only=True)
class TrialStreams:
    """Independent random streams of one trial (docs/model.md#random-streams)."""

    virtual: np.random.Generator
    """Virtual start pose and the virtual path."""
    physical: np.random.Generator
    """Physical start pose."""
    crowd: np.random.Generator
    """Moving obstacles (ORCA starts, goals and tie-break jitter)."""


def trial_streams(seed: int, path_index: int, user: int = 0) -> TrialStreams:
    """Streams of trial ``path_index`` of a run seeded with ``seed`` (of user ``user`` of the
    trial; user 0 has the streams of a single-user trial, so one user walks what it always did).

    >>> a = trial_streams(0, 3).virtual.random(); b = trial_streams(0, 3).virtual.random()
    >>> a == b
    True
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if isinstance(path_index, bool) or not isinstance(path_index, int | np.integer) or path_index < 0:
        raise ValueError(f"path_index must be a non-negative integer, got {path_index!r}")
    if isinstance(user, bool) or not isinstance(user, int | np.integer) or user < 0:
        raise ValueError(f"user must be a non-negative integer, got {user!r}")
    key = (int(path_index),) if user == 0 else (int(path_index), int(user))
    root = np.random.SeedSequence(int(seed), spawn_key=key)
    v, p, c = root.spawn(3)
    return TrialStreams(
        virtual=np.random.default_rng(v),
        physical=np.random.default_rng(p),
        crowd=np.random.default_rng(c),
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class TrialPath:
    """Everything one trial walks: start poses, the virtual entries, moving-obstacle tracks.

    ``virtual_tracks`` (K, N + 1, 2) holds, for path-synchronised virtual moving obstacles (ORCA),
    their centres after 0..N entries have been consumed; ``virtual_tracks_sync`` says whether they
    advance with the user's entries (``"path"``) or once per frame like the authors' obstacles
    (``"frame"``).
    """

    path_index: int
    physical_start: Pose
    virtual_start: Pose
    entries: np.ndarray
    virtual_tracks: np.ndarray | None = None
    virtual_tracks_sync: str = "path"
    user: int = 0
    """Which user of a multi-user trial walks it (0 for a single user)."""

    @property
    def virtual_length_m(self) -> float:
        """Length of the walked virtual path (sum of entry displacements)."""
        xy = np.vstack([[self.virtual_start.x_m, self.virtual_start.y_m], self.entries[:, :2]])
        return float(np.hypot(*np.diff(xy, axis=0).T).sum())


# --- rejection samplers (compiled: they run many thousands of times per study) ------------------
@njit(cache=True)
def _point_ok(x, y, segs, n_segs, ring_xy, ring_off, n_rings, min_clearance):
    return is_legal(x, y, ring_xy, ring_off, n_rings) and clearance(x, y, segs, n_segs) > min_clearance


@njit(cache=True)
def _corridor_free(qx, qy, wx, wy, half_width, segs, n_segs):
    """None of q→w and its two rails offset by ±half_width crosses an edge (docs/model.md#waypoints)."""
    dx = wx - qx
    dy = wy - qy
    ll = math.hypot(dx, dy)
    if ll == 0.0:
        return False
    ox = -dy / ll * half_width
    oy = dx / ll * half_width
    for i in range(n_segs):
        ax = segs[i, 0]
        ay = segs[i, 1]
        bx = segs[i, 2]
        by = segs[i, 3]
        if segments_intersect(qx, qy, wx, wy, ax, ay, bx, by):
            return False
        if segments_intersect(qx + ox, qy + oy, wx + ox, wy + oy, ax, ay, bx, by):
            return False
        if segments_intersect(qx - ox, qy - oy, wx - ox, wy - oy, ax, ay, bx, by):
            return False
    return True


def _env_arrays(env: Environment, segs: np.ndarray | None, ring_xy: np.ndarray | None):
    """Static arrays of env, or the given per-slot copies (moving obstacles placed)."""
    if segs is None:
        return env.segs[: env.n_static_segs], env.n_static_segs, env.ring_xy, env.ring_off, env.n_static_rings
    return segs, len(segs), ring_xy, env.ring_off, env.n_rings


def sample_point(
    env: Environment,
    rng: np.random.Generator,
    *,
    clearance_m: float,
    label: str = "environment",
    segs: np.ndarray | None = None,
    ring_xy: np.ndarray | None = None,
    max_tries: int = MAX_SAMPLING_TRIES,
) -> tuple[float, float]:
    """A uniform point of the boundary's bounding box that is legal with clearance > clearance_m.

    docs/model.md#start-poses: x then y uniform in the bounding box, rejection on legality and
    clearance. Moving obstacles count only if ``segs``/``ring_xy`` with their current polygons are
    given.

    Raises
    ------
    SamplingError
        After ``max_tries`` rejected draws, naming the environment and the clearance asked for.
    """
    s, n, rxy, roff, nr = _env_arrays(env, segs, ring_xy)
    x0, y0, x1, y1 = env.bounds
    for _ in range(max_tries):
        x = rng.uniform(x0, x1)
        y = rng.uniform(y0, y1)
        if _point_ok(x, y, s, n, rxy, roff, nr, clearance_m):
            return float(x), float(y)
    raise SamplingError(
        f"{label}: no legal point with clearance > {clearance_m:.2f} m found in {max_tries} "
        "random draws; the free space is too small or too narrow for the user"
    )


def sample_start_poses(world: World, streams: TrialStreams,
                       path_index: int = 0) -> tuple[Pose, Pose]:
    """Start poses ``(physical, virtual)`` of trial ``path_index`` (docs/model.md#start-poses):
    the world's fixed ones (``path.start``, :meth:`walker.types.PathSpec.start_of`) where it has
    them, else independent uniform ones.

    A drawn pose keeps a clearance of radius + reset buffer (0.70 m), its heading uniform in
    [0, 2π). The physical start also keeps that clearance from every physical moving obstacle at
    its frame-0 position (a user who starts inside a passer-by could never step away).
    """
    fixed = world.path.start_of(path_index)
    c = world.user.trigger_distance_m
    virt = fixed.virtual if fixed is not None else None
    if virt is None:
        vx, vy = sample_point(world.virtual, streams.virtual, clearance_m=c,
                              label="virtual start pose")
    phys_pose = fixed.physical if fixed is not None else None
    if phys_pose is None:
        phys = world.physical
        moving = (dict(segs=phys.segs, ring_xy=phys.ring_xy) if phys.moving_obstacles else {})
        px, py = sample_point(phys, streams.physical, clearance_m=c, label="physical start pose",
                              **moving)
    if virt is None:
        virt = Pose(x_m=vx, y_m=vy, heading_rad=streams.virtual.uniform(0.0, 2.0 * math.pi))
    if phys_pose is None:
        phys_pose = Pose(x_m=px, y_m=py, heading_rad=streams.physical.uniform(0.0, 2.0 * math.pi))
    return phys_pose, virt


def sample_waypoint(
    env: Environment,
    q: tuple[float, float],
    rng: np.random.Generator,
    *,
    min_distance_m: float,
    max_distance_m: float,
    half_width_m: float,
    clearance_m: float,
    label: str = "virtual path",
    segs: np.ndarray | None = None,
    ring_xy: np.ndarray | None = None,
    max_tries: int = MAX_SAMPLING_TRIES,
) -> tuple[float, float]:
    """Next waypoint from q (docs/model.md#waypoints, step 1).

    r ~ U[min, max], φ ~ U[−π, π] (world angle), w = q + r·u(φ); accepted iff w is legal, the
    corridor of half-width ``half_width_m`` (the user radius) from q to w crosses no edge, and the
    clearance of w exceeds ``clearance_m``.
    """
    s, n, rxy, roff, nr = _env_arrays(env, segs, ring_xy)
    qx, qy = q
    for _ in range(max_tries):
        r = rng.uniform(min_distance_m, max_distance_m)
        phi = rng.uniform(-math.pi, math.pi)
        wx = qx + r * math.cos(phi)
        wy = qy + r * math.sin(phi)
        if _point_ok(wx, wy, s, n, rxy, roff, nr, clearance_m) and _corridor_free(
            qx, qy, wx, wy, half_width_m, s, n
        ):
            return float(wx), float(wy)
    raise SamplingError(
        f"{label}: no waypoint {min_distance_m:g}–{max_distance_m:g} m from ({qx:.3f}, {qy:.3f}) "
        f"with a free {2 * half_width_m:g} m corridor and clearance > {clearance_m:.2f} m "
        f"in {max_tries} draws"
    )


def expand_waypoints(
    start: Pose, waypoints: np.ndarray, *, step_m: float, turn_step_rad: float
) -> np.ndarray:
    """Per-frame entries for walking through ``waypoints`` from ``start`` (docs/model.md#waypoints, step 2).

    Turn in place toward each waypoint at ``turn_step_rad`` per frame (plus one remainder entry),
    then walk straight at ``step_m`` per frame; the last walking entry is exactly the waypoint.
    Headings are unwrapped.

    >>> e = expand_waypoints(Pose(x_m=0, y_m=0, heading_rad=0), np.array([[0.12, 0.0]]),
    ...                      step_m=0.05, turn_step_rad=math.pi / 40)
    >>> e.round(3).tolist()
    [[0.05, 0.0, 0.0], [0.1, 0.0, 0.0], [0.12, 0.0, 0.0]]
    """
    chunks: list[np.ndarray] = []
    qx, qy, th = float(start.x_m), float(start.y_m), float(start.heading_rad)
    for wx, wy in np.asarray(waypoints, dtype=np.float64):
        delta = signed_angle(math.cos(th), math.sin(th), wx - qx, wy - qy)
        n_t = abs(int(delta / turn_step_rad))
        sgn = 1.0 if delta > 0 else -1.0 if delta < 0 else 0.0
        turns = th + sgn * turn_step_rad * np.arange(1, n_t + 1)
        rem = abs(delta) - n_t * turn_step_rad
        if rem != 0.0:
            turns = np.append(turns, (turns[-1] if n_t else th) + sgn * rem)
        if len(turns):
            th = float(turns[-1])
            chunks.append(np.column_stack([np.full(len(turns), qx), np.full(len(turns), qy), turns]))
        length = math.hypot(wx - qx, wy - qy)
        n_w = int(length / step_m)
        i = np.arange(1, n_w + 1, dtype=np.float64)
        walk = np.column_stack([qx + i * step_m * math.cos(th), qy + i * step_m * math.sin(th),
                                np.full(n_w, th)])
        if length - step_m * n_w != 0.0:
            walk = np.vstack([walk, [wx, wy, th]])
        elif n_w:
            walk[-1, :2] = (wx, wy)
        chunks.append(walk)
        qx, qy = float(wx), float(wy)
    if not chunks:
        return np.empty((0, 3))
    return np.ascontiguousarray(np.vstack(chunks))
