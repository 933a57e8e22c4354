"""Virtual paths and start poses (docs/model.md#paths): path models registered by name.

A path is an array of per-frame *entries* ``(x_m, y_m, heading_rad)``; the heading is unwrapped
(it accumulates past ±π). Each accepted normal frame of the simulation consumes one entry. Path
models are registered by name in :data:`PATH_MODELS`; each is ``generate(world, streams,
path_index) -> TrialPath``.

Randomness: every function takes an explicit ``numpy.random.Generator``; :func:`trial_streams`
derives the independent streams of one trial from ``(seed, path_index)`` so that path k is the same
for every controller and every run with that seed (docs/model.md#random-streams).

The ``waypoints`` model can instead draw from the authors' C ``rand()`` stream (``path.rng:
c_rand``, docs/model.md#c-rand): one stream for all paths of a run, so path k depends on paths
0..k−1; :func:`generate_trial` still returns path k for any k in any order, in any process.

Modules: :mod:`walker.paths.base` (streams, start poses, samplers, expansion),
:mod:`walker.paths.waypoints` (``waypoints``, ``file``), :mod:`walker.paths.crowd` (``orca``),
:mod:`walker.paths.authors` and :mod:`walker.paths.crand` (the authors' C ``rand()`` stream).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from walker.errors import ConfigError
from walker.paths.base import (
    TrialPath,
    TrialStreams,
    expand_waypoints,
    sample_point,
    sample_start_poses,
    sample_waypoint,
    trial_streams,
)
from walker.paths.openrdw import OPENRDW_PATH_MODELS
from walker.paths.waypoints import file_path, waypoint_path
from walker.types import Pose
from walker.world import World

__all__ = [
    "TrialPath",
    "TrialStreams",
    "trial_streams",
    "sample_point",
    "sample_start_poses",
    "sample_waypoint",
    "expand_waypoints",
    "waypoint_path",
    "file_path",
    "PATH_MODELS",
    "generate_trial",
    "generate_group",
    "path_rng",
    "check_rng",
]


def _static_model(fn: Callable[[World, TrialStreams, Pose], np.ndarray]):
    def generate(world: World, streams: TrialStreams, path_index: int) -> TrialPath:
        phys, virt = sample_start_poses(world, streams, path_index)
        return TrialPath(path_index=path_index, physical_start=phys, virtual_start=virt,
                         entries=fn(world, streams, virt))

    generate.__doc__ = fn.__doc__
    return generate


def _orca_model(world: World, streams: TrialStreams, path_index: int) -> TrialPath:
    """ORCA crowds: the user and the virtual moving obstacles walk to random goals (docs/model.md#orca)."""
    from walker.paths.crowd import orca_trial  # rvo2 is imported only there

    return orca_trial(world, streams, path_index)


PATH_MODELS: dict[str, Callable[[World, TrialStreams, int], TrialPath]] = {
    "waypoints": _static_model(waypoint_path),
    "file": _static_model(file_path),
    "orca": _orca_model,
}
"""Path models by name: ``generate(world, streams, path_index) -> TrialPath``."""

# OpenRDW's generators and the replay of a recorded walk (walker.paths.openrdw)
PATH_MODELS.update(OPENRDW_PATH_MODELS)


def path_rng(world: World) -> str:
    """The random stream of ``world``'s paths: ``"c_rand"`` or ``"numpy"`` (every model but
    ``waypoints`` draws from numpy)."""
    if world.path.model != "waypoints":
        return "numpy"
    return str(world.path.params.get("rng", "numpy"))


def check_rng(world: World, rng: str, seed: int | None = None) -> None:
    """Raise :class:`~walker.errors.ConfigError` unless ``world``'s paths can be drawn from
    stream ``rng`` (with run seed ``seed``, if given).

    ``c_rand`` needs the ``waypoints`` model, static environments (the authors' samplers know no
    moving obstacles) and a seed that C's ``srand`` takes (0 <= seed < 2**32).
    """
    from walker.defaults import PATH_RNGS

    if rng not in PATH_RNGS:
        raise ConfigError(f"unknown path rng {rng!r} (expected one of {', '.join(PATH_RNGS)})")
    if rng != "c_rand":
        return
    if world.path.model != "waypoints":
        raise ConfigError(f"{world.label}: rng 'c_rand' draws the 'waypoints' path model, this "
                          f"world's path model is {world.path.model!r}")
    for name, env in (("physical", world.physical), ("virtual", world.virtual)):
        if env.moving_obstacles:
            raise ConfigError(f"{world.label}: rng 'c_rand' needs environments without moving "
                              f"obstacles; {name} has {len(env.moving_obstacles)}")
    if seed is not None and not 0 <= int(seed) < 2**32:
        raise ConfigError(f"rng 'c_rand' seeds C's srand with an unsigned int: expected a seed "
                          f"in [0, 2**32), got {seed}")


def generate_trial(world: World, seed: int, path_index: int) -> TrialPath:
    """Start poses and virtual path of trial ``path_index`` (identical for every controller).

    With ``path.rng: c_rand`` the authors' stream (:func:`walker.paths.authors.c_rand_trial`);
    otherwise the model's own generator on :func:`trial_streams` of ``(seed, path_index)``.
    """
    if path_rng(world) == "c_rand":
        from walker.paths.authors import c_rand_trial

        return c_rand_trial(world, seed, path_index)
    return PATH_MODELS[world.path.model](world, trial_streams(seed, path_index), path_index)


def generate_group(world: World, seed: int, path_index: int, users: int) -> list[TrialPath]:
    """The paths of trial ``path_index`` for ``users`` users sharing the physical room.

    User 0 walks :func:`generate_trial`'s path (a single-user trial's); user u walks one of its
    own, from the streams of ``(seed, path_index, u)``, in its own copy of the virtual world.
    Physical starts keep apart: each user starts at least the trigger distance from the bodies of
    the users before it (docs/model.md#users). A fixed start (``path.start``) is user 0's.
    """
    from dataclasses import replace

    group = [generate_trial(world, seed, path_index)]
    # a fixed start (path.start) is user 0's; the others draw theirs
    drawn = replace(world, path=replace(world.path, start=())) if world.path.start else world
    for u in range(1, users):
        streams = trial_streams(seed, path_index, user=u)
        trial = PATH_MODELS[world.path.model](drawn, streams, path_index)
        start = _start_apart(world, trial.physical_start, group, streams)
        group.append(replace(trial, physical_start=start, user=u))
    return group


def _start_apart(world: World, start: Pose, others: list[TrialPath], streams) -> Pose:
    """``start``, or a new physical start (same heading) if it is too close to the others'."""
    user = world.user
    need = user.trigger_distance_m + user.radius_m  # centre to the other body's edge
    xy = np.array([[t.physical_start.x_m, t.physical_start.y_m] for t in others])
    if np.hypot(*(xy - (start.x_m, start.y_m)).T).min() > need:
        return start
    env = world.physical.with_users(len(others), user.radius_m)
    segs, rings = env.slot_arrays(1)
    from walker.world import place_moving_obstacles

    centres = np.array([m.trajectory[0] if m.trajectory is not None else (0.0, 0.0)
                        for m in env.moving_obstacles[: -len(others)]] + xy.tolist())
    place_moving_obstacles(segs[0], rings[0], centres.reshape(-1, 2), env.moving_radii,
                           env.moving_sides, env.n_static_segs,
                           int(env.ring_off[env.n_static_rings]))
    x, y = sample_point(env, streams.physical, clearance_m=user.trigger_distance_m,
                        label=f"physical start pose of user {len(others)}", segs=segs[0],
                        ring_xy=rings[0])
    return Pose(x_m=x, y_m=y, heading_rad=start.heading_rad)
