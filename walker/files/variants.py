"""Study sweeps: variants of a world (a room scaled to a size, another path model).

A study file's ``sweep:`` (docs/model.md#sweeps) runs every combination of its values. The
values that change a *world* are applied here, after the world is loaded, so one world file serves
every point of the sweep: ``room_size_m`` scales the physical environment about its bounding-box
centre so that the box's longer side has that length (walls, obstacles, moving obstacles' tracks
and the room's centre alike), ``path_model`` replaces the path model by another with its default
parameters. A variant's world is labelled ``name[key=value,...]`` in trials.csv.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from types import MappingProxyType

import numpy as np

from walker.errors import ConfigError, WorldError
from walker.types import EnvironmentSpec, PathSpec, frozen_array
from walker.world import Environment, World

__all__ = ["WORLD_SWEEPS", "apply_variant", "variant_label", "parse_label"]

WORLD_SWEEPS = ("room_size_m", "path_model")
"""Sweep keys that change the world (the others, ``reset`` and ``users``, change the run)."""

_LABEL = re.compile(r"^(?P<name>[^\[\]]+)\[(?P<args>[^\[\]]*)\]$")


def variant_label(name: str, variant: Sequence[tuple[str, object]]) -> str:
    """``exp1`` or ``exp1[room_size_m=10]``."""
    parts = [f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in variant]
    return f"{name}[{','.join(parts)}]" if parts else name


def parse_label(label: str) -> tuple[str, dict[str, str]]:
    """The inverse of :func:`variant_label`: ``(name, {key: value})``."""
    m = _LABEL.match(label)
    if not m:
        return label, {}
    pairs = [p.split("=", 1) for p in m["args"].split(",") if "=" in p]
    return m["name"], {k: v for k, v in pairs}


def _scaled(spec: EnvironmentSpec, factor: float, cx: float, cy: float) -> EnvironmentSpec:
    def tf(a: np.ndarray) -> np.ndarray:
        return frozen_array((np.asarray(a) - (cx, cy)) * factor + (cx, cy))

    moving = tuple(dataclasses.replace(m, radius_m=m.radius_m,
                                       trajectory=None if m.trajectory is None
                                       else tf(m.trajectory))
                   for m in spec.moving_obstacles)
    center = None if spec.center is None else tuple(tf([spec.center])[0])
    return dataclasses.replace(spec, boundary=tf(spec.boundary),
                               obstacles=tuple(tf(o) for o in spec.obstacles),
                               moving_obstacles=moving, center=center)


def apply_variant(world: World, variant: Sequence[tuple[str, object]]) -> World:
    """``world`` with the world-changing values of ``variant`` applied (and relabelled)."""
    from walker.defaults import PATH_MODEL_PARAMS

    own = [(k, v) for k, v in variant if k in WORLD_SWEEPS]
    if not own:
        return world
    out = world
    for key, value in own:
        if key == "room_size_m":
            x0, y0, x1, y1 = out.physical.bounds
            factor = float(value) / max(x1 - x0, y1 - y0)
            spec = _scaled(out.physical.spec, factor, 0.5 * (x0 + x1), 0.5 * (y0 + y1))
            out = dataclasses.replace(out, physical=Environment(spec))
            if not out.physical.free_space.buffer(-out.user.trigger_distance_m).area > 0:
                raise WorldError(f"scaled to room_size_m = {value:g}, the physical room leaves "
                                 f"no position {out.user.trigger_distance_m:.2f} m from every "
                                 "wall and obstacle", path=str(world.source or world.name),
                                 key="sweep.room_size_m")
        elif key == "path_model":
            if value not in PATH_MODEL_PARAMS:
                raise ConfigError(f"sweep: unknown path model {value!r}")
            params = {n: p.default for n, p in PATH_MODEL_PARAMS[str(value)].items()}
            out = dataclasses.replace(out, path=PathSpec(model=str(value),
                                                         params=MappingProxyType(params)))
    return dataclasses.replace(out, name=variant_label(world.label, own), source=None)
