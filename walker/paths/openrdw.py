"""OpenRDW's path generators and the replay of a recorded walk (docs/model.md#openrdw-paths).

OpenRDW (github.com/yaoling1997/OpenRDW, ``Movement/VirtualPathGenerator.cs`` and
``Others/GlobalConfiguration.cs``) builds its paths by the rule *walk, then turn*: from the start,
walk a leg, turn, walk the next leg, ..., until the path is 400 m long (the last leg shortened to
land on it). walker draws the same shapes from the trial's ``streams.virtual`` Generator, one
shape per trial, and lays each one from the trial's virtual start pose (its first leg along the
start heading, as OpenRDW's ``alignToInitialForward``). The legs are expanded into per-frame
entries turn-then-walk like every static path (docs/model.md#waypoints, step 2), with the turn
angles the generator drew (so a drawn 180° turn is a 180° turn, whatever its sign).

OpenRDW's virtual space is open: it has no walls. In a world whose virtual room is bounded, a path
must fit: every leg keeps the tests of the random-waypoint sampler (each waypoint legal with a
clearance > radius + buffer, a free corridor of the user's width along each leg). The virtual
start pose is redrawn until the whole path fits, at most
:data:`~walker.defaults.MAX_PLACEMENT_TRIES` times, then a :class:`~walker.errors.SamplingError`
says so; the loader refuses at once a path whose shape cannot fit anywhere.

``replay`` walks a recorded walk (``x,y,t`` rows) at the recorded speed, pauses included,
resampled at the user's timestep (docs/model.md#replay).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Callable

import numpy as np
from numba import njit

from walker.defaults import MAX_PLACEMENT_TRIES
from walker.errors import SamplingError
from walker.paths.base import (
    TrialPath,
    TrialStreams,
    _corridor_free,
    _point_ok,
    sample_point,
    sample_start_poses,
)
from walker.types import Pose
from walker.world import World

__all__ = [
    "OPENRDW_PATH_MODELS",
    "SHAPES",
    "expand_legs",
    "shape_waypoints",
    "replay_frames",
    "replay_entries",
    "fixed_shape",
]

_EPS = 1e-9  # rounding of leg and turn lengths to whole frames (rad or m)


# --- shapes: legs and the turns between them ------------------------------------------------------
def _walk_then_turn(length: float, leg: Callable[[], float], turn: Callable[[], float]):
    """OpenRDW's rule: draw a leg, then a turn, until ``length``; the last leg lands on it.

    Returns ``(legs, turns)`` with ``len(turns) == len(legs) - 1`` (the turn drawn after the last
    leg is dropped: OpenRDW's own comment calls it redundant).
    """
    legs: list[float] = []
    turns: list[float] = []
    total = 0.0
    while True:
        d = leg()
        last = total + d >= length
        if last:
            d = length - total
        legs.append(d)
        total += d
        if last:
            return np.array(legs), np.array(turns)
        turns.append(turn())


def _random_turn(p, rng: np.random.Generator):
    """Legs U(min_leg_m, max_leg_m), turns U(−max_turn_deg, max_turn_deg) (OpenRDW RandomTurn)."""
    a = math.radians(p["max_turn_deg"])
    return _walk_then_turn(p["length_m"], lambda: rng.uniform(p["min_leg_m"], p["max_leg_m"]),
                           lambda: rng.uniform(-a, a))


def _turn_90(p, rng: np.random.Generator):
    """Legs U(min_leg_m, max_leg_m), turns ±turn_deg with a random sign (OpenRDW _90Turn)."""
    a = math.radians(p["turn_deg"])
    return _walk_then_turn(p["length_m"], lambda: rng.uniform(p["min_leg_m"], p["max_leg_m"]),
                           lambda: -a if rng.random() < 0.5 else a)


def _straight(p, rng: np.random.Generator):
    """One straight line of length_m (OpenRDW StraightLine: 20 legs of 20 m, no turn)."""
    return np.array([p["length_m"]]), np.empty(0)


def _sawtooth(p, rng: np.random.Generator):
    """Legs of leg_m, turns of turn_deg alternating right, left, right, ... (OpenRDW Sawtooth)."""
    a = math.radians(p["turn_deg"])
    n = int(math.ceil(p["length_m"] / p["leg_m"] - 1e-6))
    legs = np.full(n, p["leg_m"])
    legs[-1] = p["length_m"] - p["leg_m"] * (n - 1)
    # OpenRDW's first turn is +140° in its clockwise-positive convention: a right turn
    return legs, np.where(np.arange(n - 1) % 2 == 0, -a, a)


def _circle(p, rng: np.random.Generator):
    """A circle of circumference length_m as `chords` chords, counter-clockwise (OpenRDW Circle)."""
    n = int(p["chords"])
    r = p["length_m"] / (2.0 * math.pi)
    return np.full(n, 2.0 * r * math.sin(math.pi / n)), np.full(n - 1, 2.0 * math.pi / n)


def _figure_eight(p, rng: np.random.Generator):
    """Two circles of length_m / 2 each, `chords` chords each, left then right (OpenRDW FigureEight)."""
    n = int(p["chords"])
    r = p["length_m"] / (4.0 * math.pi)
    a = 2.0 * math.pi / n
    turns = np.concatenate([np.full(n - 1, a), [0.0], np.full(n - 1, -a)])
    return np.full(2 * n, 2.0 * r * math.sin(math.pi / n)), turns


SHAPES: dict[str, Callable] = {
    "random_turn": _random_turn,
    "turn_90": _turn_90,
    "straight": _straight,
    "sawtooth": _sawtooth,
    "circle": _circle,
    "figure_eight": _figure_eight,
}
"""``shape(params, rng) -> (legs_m, turns_rad)`` of each OpenRDW generator (turn k comes between
leg k and leg k + 1; + = left)."""

_RANDOM = {"random_turn", "turn_90"}


def fixed_shape(model: str) -> bool:
    """Does the model lay the same shape in every trial (only its placement is random)?"""
    return model in SHAPES and model not in _RANDOM


def shape_waypoints(legs: np.ndarray, turns: np.ndarray, start: Pose) -> np.ndarray:
    """The (len(legs) + 1, 2) corners of the path laid from ``start``: the start, then each leg's end."""
    heading = start.heading_rad + np.concatenate([[0.0], np.cumsum(turns)])
    steps = np.column_stack([legs * np.cos(heading), legs * np.sin(heading)])
    return np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)]) + (start.x_m, start.y_m)


def expand_legs(start: Pose, legs: np.ndarray, turns: np.ndarray, *, step_m: float,
                turn_step_rad: float) -> np.ndarray:
    """Per-frame entries of walking ``legs`` from ``start`` with ``turns`` between them.

    As :func:`walker.paths.expand_waypoints`, turn then walk: a turn of Δ is |Δ| / turn_step
    entries in place (plus one remainder entry), a leg of L is L / step walking entries (plus one
    remainder entry ending exactly at the leg's end). The turn angles are used as drawn, so the
    heading (unwrapped) is the start heading plus the sum of the turns so far.

    >>> e = expand_legs(Pose(x_m=0, y_m=0, heading_rad=0), np.array([0.1, 0.1]),
    ...                 np.array([math.pi / 2]), step_m=0.05, turn_step_rad=math.pi / 4)
    >>> e[:, :2].round(2).tolist()
    [[0.05, 0.0], [0.1, 0.0], [0.1, 0.0], [0.1, 0.0], [0.1, 0.05], [0.1, 0.1]]
    >>> e[:, 2].round(3).tolist()
    [0.0, 0.0, 0.785, 1.571, 1.571, 1.571]
    """
    corners = shape_waypoints(legs, turns, start)
    chunks: list[np.ndarray] = []
    th = float(start.heading_rad)
    for k, length in enumerate(np.asarray(legs, dtype=np.float64)):
        qx, qy = corners[k]
        if k > 0:
            delta = float(turns[k - 1])
            n_t = int(abs(delta) / turn_step_rad + _EPS)
            sgn = math.copysign(1.0, delta)
            hs = th + sgn * turn_step_rad * np.arange(1, n_t + 1)
            if abs(delta) - n_t * turn_step_rad > _EPS:
                hs = np.append(hs, th + delta)
            elif n_t:
                hs[-1] = th + delta
            if len(hs):
                chunks.append(np.column_stack([np.full(len(hs), qx), np.full(len(hs), qy), hs]))
            th += delta
        n_w = int(length / step_m + _EPS)
        i = np.arange(1, n_w + 1, dtype=np.float64)
        c, s = math.cos(th), math.sin(th)
        walk = np.column_stack([qx + i * step_m * c, qy + i * step_m * s, np.full(n_w, th)])
        if length - n_w * step_m > _EPS:
            walk = np.vstack([walk, [corners[k + 1, 0], corners[k + 1, 1], th]])
        elif n_w:
            walk[-1, :2] = corners[k + 1]
        chunks.append(walk)
    if not chunks:
        return np.empty((0, 3))
    return np.ascontiguousarray(np.vstack(chunks))


# --- fitting a path into the virtual room --------------------------------------------------------
@njit(cache=True)
def _fits(xy, segs, n_segs, ring_xy, ring_off, n_rings, min_clearance, half_width):
    """Every corner legal with clearance, every leg with a free corridor (the waypoint tests)."""
    for k in range(1, xy.shape[0]):
        if not _point_ok(xy[k, 0], xy[k, 1], segs, n_segs, ring_xy, ring_off, n_rings,
                         min_clearance):
            return False
        if not _corridor_free(xy[k - 1, 0], xy[k - 1, 1], xy[k, 0], xy[k, 1], half_width,
                              segs, n_segs):
            return False
    return True


def _place(world: World, streams: TrialStreams, local: np.ndarray, virt: Pose, what: str,
           length_m: float, path_index: int) -> Pose:
    """A virtual start pose from which the path ``local`` (laid from (0, 0) heading +x) fits.

    The first try is ``virt`` (:func:`sample_start_poses`'s virtual start); each further try
    draws a new virtual start position and heading from ``streams.virtual``. A fixed virtual
    start (``path.start``) is the only try.
    """
    env, user = world.virtual, world.user
    c = user.trigger_distance_m
    s, n = env.segs[: env.n_static_segs], env.n_static_segs
    start = world.path.start_of(path_index)
    fixed = start is not None and start.virtual is not None
    for k in range(1 if fixed else MAX_PLACEMENT_TRIES):
        if k:
            x, y = sample_point(env, streams.virtual, clearance_m=c, label="virtual start pose")
            virt = Pose(x_m=x, y_m=y, heading_rad=streams.virtual.uniform(0.0, 2.0 * math.pi))
        ch, sh = math.cos(virt.heading_rad), math.sin(virt.heading_rad)
        xy = np.column_stack([virt.x_m + ch * local[:, 0] - sh * local[:, 1],
                              virt.y_m + sh * local[:, 0] + ch * local[:, 1]])
        if _fits(xy, s, n, env.ring_xy, env.ring_off, env.n_static_rings, c, user.radius_m):
            return virt
    x0, y0 = local.min(axis=0)
    x1, y1 = local.max(axis=0)
    if fixed:
        raise SamplingError(
            f"virtual path: the {what} path ({length_m:.0f} m, {x1 - x0:.0f} × {y1 - y0:.0f} m) "
            f"laid from the fixed virtual start (path.start) of path {path_index} crosses a wall "
            f"or obstacle or comes closer than {c:.2f} m to one: move the start, or use a larger "
            "virtual room or a shorter path.length_m")
    raise SamplingError(
        f"virtual path: the {what} path ({length_m:.0f} m, {x1 - x0:.0f} × {y1 - y0:.0f} m) fits "
        f"nowhere in the virtual room: {MAX_PLACEMENT_TRIES} start poses tried, each takes it "
        f"across a wall or obstacle or closer than {c:.2f} m to one; OpenRDW's paths assume an "
        "open virtual space: use a larger virtual room (worlds/environments/openrdw-open.yaml) or "
        "a shorter path.length_m"
    )


def _shape_model(name: str):
    shape = SHAPES[name]

    def generate(world: World, streams: TrialStreams, path_index: int) -> TrialPath:
        phys, virt = sample_start_poses(world, streams, path_index)
        legs, turns = shape(world.path.params, streams.virtual)
        local = shape_waypoints(legs, turns, Pose(x_m=0.0, y_m=0.0, heading_rad=0.0))
        virt = _place(world, streams, local, virt, name.replace("_", " "), float(legs.sum()),
                      path_index)
        entries = expand_legs(virt, legs, turns, step_m=world.user.step_m,
                              turn_step_rad=world.user.turn_step_rad)
        return TrialPath(path_index=path_index, physical_start=phys, virtual_start=virt,
                         entries=entries)

    first = (shape.__doc__ or "").split("\n")[0].rstrip(".")
    generate.__doc__ = f"{first} (docs/model.md#openrdw-paths)"
    generate.__name__ = name
    return generate


# --- replay of a recorded walk -------------------------------------------------------------------
@njit(cache=True)
def _resampled_entries(pos, threshold):
    """Walking and standing entries from per-frame positions (docs/model.md#replay)."""
    k = pos.shape[0] - 1
    out = np.empty((k, 3))
    qx, qy = pos[0, 0], pos[0, 1]
    h = 0.0
    first = -1
    for i in range(1, k + 1):
        dx, dy = pos[i, 0] - qx, pos[i, 1] - qy
        if math.hypot(dx, dy) > threshold:
            a = math.atan2(dy, dx)
            if first < 0:
                first = i - 1
                h = a
            else:
                d = (a - h) % (2.0 * math.pi)  # wrapped into (−π, π], unwrapped heading
                if d > math.pi:
                    d -= 2.0 * math.pi
                h += d
            qx, qy = pos[i, 0], pos[i, 1]
        out[i - 1, 0] = qx
        out[i - 1, 1] = qy
        out[i - 1, 2] = h
    if first > 0:
        out[:first, 2] = out[first, 2]  # standing before the first step: the first heading
    return out, first


def replay_frames(xy: np.ndarray, t: np.ndarray, timestep_s: float) -> np.ndarray:
    """Positions of a recorded walk at t0, t0 + dt, t0 + 2 dt, ... and at its last time (linear
    interpolation between samples): ceil((t_end − t0) / dt) + 1 positions."""
    duration = float(t[-1] - t[0])
    k = int(math.ceil(duration / timestep_s - _EPS))
    times = np.minimum(t[0] + timestep_s * np.arange(k + 1), t[-1])
    return np.column_stack([np.interp(times, t, xy[:, 0]), np.interp(times, t, xy[:, 1])])


def replay_entries(xy: np.ndarray, t: np.ndarray, *, timestep_s: float,
                   pause_speed_mps: float) -> np.ndarray:
    """Entries of a recorded walk in its recorded coordinates, one per frame.

    A frame whose position (resampled at ``timestep_s``) is more than ``pause_speed_mps ×
    timestep_s`` from the last walked position is a walking entry to it, heading along that
    displacement (unwrapped); any other frame is a standing entry (the last position and heading:
    no displacement, no turn). Frames before the first step stand facing the first step's heading.
    ``ValueError`` if the walk never moves that far.
    """
    entries, first = _resampled_entries(replay_frames(xy, t, timestep_s),
                                        pause_speed_mps * timestep_s)
    if first < 0:
        raise ValueError("the recorded walk never moves faster than pause_speed_mps")
    return entries


_REPLAYS: OrderedDict[tuple[int, float, float], tuple[np.ndarray, np.ndarray, np.ndarray]] = \
    OrderedDict()


def _replay_cached(recorded: np.ndarray, timestep_s: float, pause_speed_mps: float):
    """The first position and the entries of a recorded walk (x,y,t rows), resampled once per
    loaded walk: the cache holds the rows it was made from, so a key is never another's."""
    key = (id(recorded), timestep_s, pause_speed_mps)
    hit = _REPLAYS.get(key)
    if hit is None or hit[0] is not recorded:
        e = replay_entries(recorded[:, :2], recorded[:, 2], timestep_s=timestep_s,
                           pause_speed_mps=pause_speed_mps)
        e.setflags(write=False)
        hit = _REPLAYS[key] = (recorded, recorded[0, :2].copy(), e)
        while len(_REPLAYS) > 8:
            _REPLAYS.popitem(last=False)
    _REPLAYS.move_to_end(key)
    return hit[1], hit[2]


def _replay(world: World, streams: TrialStreams, path_index: int) -> TrialPath:
    """A recorded walk (x,y,t) at its recorded speed and pauses, resampled per frame"""
    p, user = world.path.params, world.user
    origin, rec = _replay_cached(world.path.recorded, user.timestep_s, float(p["pause_speed_mps"]))
    h0 = float(rec[0, 2])
    phys, virt = sample_start_poses(world, streams, path_index)
    if p["placement"] == "recorded":
        virt = Pose(x_m=float(origin[0]), y_m=float(origin[1]), heading_rad=h0)
        return TrialPath(path_index=path_index, physical_start=phys, virtual_start=virt,
                         entries=np.array(rec))
    c, s = math.cos(-h0), math.sin(-h0)  # the recording in a frame where its first step is +x
    d = rec[:, :2] - origin
    local = np.column_stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]])
    pts = np.vstack([[0.0, 0.0], local])
    pts = pts[np.r_[True, (np.diff(pts, axis=0) != 0.0).any(axis=1)]]  # the walked positions
    length = float(np.hypot(*np.diff(pts, axis=0).T).sum())
    virt = _place(world, streams, pts, virt, "replay", length, path_index)
    ch, sh = math.cos(virt.heading_rad), math.sin(virt.heading_rad)
    entries = np.column_stack([virt.x_m + ch * local[:, 0] - sh * local[:, 1],
                               virt.y_m + sh * local[:, 0] + ch * local[:, 1],
                               rec[:, 2] - h0 + virt.heading_rad])
    return TrialPath(path_index=path_index, physical_start=phys, virtual_start=virt,
                     entries=entries)


_replay.__doc__ = (_replay.__doc__ or "") + " (docs/model.md#replay)"

OPENRDW_PATH_MODELS: dict[str, Callable[[World, TrialStreams, int], TrialPath]] = {
    **{name: _shape_model(name) for name in SHAPES},
    "replay": _replay,
}
"""OpenRDW's path models by name, ``generate(world, streams, path_index) -> TrialPath``."""
