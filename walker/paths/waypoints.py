"""Static-scene path models: random waypoints (``waypoints``) and waypoints from a CSV (``file``)."""

from __future__ import annotations

import numpy as np

from walker.paths.authors import expand_waypoints
from walker.paths.base import TrialStreams, sample_waypoint
from walker.types import Pose
from walker.world import World

__all__ = ["waypoint_path", "file_path"]


def _expand(world: World, start: Pose, wps: np.ndarray) -> np.ndarray:
    """Turn-then-walk entries; in the authors' float32 with ``simulation.arithmetic: authors``
    (docs/model.md#arithmetic)."""
    return expand_waypoints(start, wps, step_m=world.user.step_m,
                            turn_step_rad=world.user.turn_step_rad,
                            arithmetic="float32" if world.rules.authors_arithmetic else "float64")


def waypoint_path(world: World, streams: TrialStreams, virtual_start: Pose) -> np.ndarray:
    """Azmandian-style random waypoints (docs/model.md#waypoints): entries of one static-scene path."""
    p = world.path.params
    user = world.user
    q = (virtual_start.x_m, virtual_start.y_m)
    wps = np.empty((int(p["waypoints"]), 2))
    for k in range(len(wps)):
        q = sample_waypoint(
            world.virtual, q, streams.virtual,
            min_distance_m=float(p["min_distance_m"]), max_distance_m=float(p["max_distance_m"]),
            half_width_m=user.radius_m, clearance_m=user.trigger_distance_m,
        )
        wps[k] = q
    return _expand(world, virtual_start, wps)


def file_path(world: World, streams: TrialStreams, virtual_start: Pose) -> np.ndarray:
    """Waypoints read from a CSV file (x,y rows), expanded turn-then-walk (docs/model.md#file-paths).

    The loader read and checked the file; its rows are ``world.path.recorded``.
    """
    return _expand(world, virtual_start, world.path.recorded)
