"""Worlds: a physical and a virtual :class:`Environment`, the user, the path model.

An :class:`Environment` is immutable. It carries the validated rings, their shapely polygons (for
people and plots) and the prepared arrays the compiled kernels use (``walker.geometry`` conventions):
every edge once, oriented with free space on its left; one proximity object per boundary edge and
one per obstacle; all rings stacked. Moving obstacles are appended after the static geometry, at
their first position; the simulation rewrites their vertices every frame.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from types import MappingProxyType

import numpy as np
import shapely
from numba import njit
from shapely.geometry import Polygon

from walker.defaults import CENTER_TOLERANCE_M
from walker.geometry import ring_segments
from walker.types import (
    ControllerSetting,
    EnvironmentSpec,
    MovingObstacleSpec,
    PathSpec,
    ResetSetting,
    SimulationRules,
    UserSpec,
    frozen_array,
)

__all__ = ["Environment", "World", "ObjectKind", "regular_polygon", "place_moving_obstacles",
           "place_polygon", "unit_polygon",
           "CENTER_CHOICES"]

SOLID_FRAME_M = 1000.0
"""How far beyond the boundary's bounding box the solid frame around a room reaches at least
(:attr:`Environment.solid_pieces`)."""

CENTER_CHOICES = ("room", "origin", "bbox")
"""Which point a controller or reset policy steers toward (see :meth:`Environment.named_center`):
the room's centre (:attr:`Environment.center`), the world origin (the authors' hard-coded
centre) or the boundary's bounding-box centre."""


class ObjectKind:
    """Kinds of proximity objects (values stored in ``Environment.obj_kind``)."""

    WALL = 0
    OBSTACLE = 1
    MOVING = 2
    USER = 3
    """Another user's body (multi-user trials, docs/model.md#users): moving, never paused."""


def regular_polygon(cx: float, cy: float, radius_m: float, sides: int) -> np.ndarray:
    """Counter-clockwise regular polygon for a moving circle, vertex k at angle 2πk/sides
    (docs/model.md#moving-obstacles).

    >>> regular_polygon(0.0, 0.0, 1.0, 4).round(12).tolist()[:2]
    [[1.0, 0.0], [0.0, 1.0]]
    """
    k = np.arange(sides, dtype=np.float64)
    ang = 2.0 * math.pi * k / sides
    return np.column_stack([cx + radius_m * np.cos(ang), cy + radius_m * np.sin(ang)])


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Environment:
    """One environment (physical or virtual) with its prepared arrays.

    Attributes
    ----------
    boundary : (N, 2) float64, counter-clockwise
    obstacles : tuple of (K, 2) float64 rings, counter-clockwise
    moving_obstacles : tuple of MovingObstacleSpec
    segs : (M, 4) float64 edges, free space on the left: boundary, obstacles, then moving ones
    seg_obj, obj_kind : proximity object of each edge, and each object's :class:`ObjectKind`
    ring_xy, ring_off : stacked rings (0 = boundary)
    """

    spec: EnvironmentSpec
    segs: np.ndarray = field(init=False, repr=False)
    seg_obj: np.ndarray = field(init=False, repr=False)
    obj_kind: np.ndarray = field(init=False, repr=False)
    ring_xy: np.ndarray = field(init=False, repr=False)
    ring_off: np.ndarray = field(init=False, repr=False)
    n_static_segs: int = field(init=False)
    n_static_rings: int = field(init=False)

    def __post_init__(self) -> None:
        spec = self.spec
        segs = [ring_segments(spec.boundary, free_on_left=True)]
        n_b = len(spec.boundary)
        seg_obj = [np.arange(n_b)]
        kinds = [np.full(n_b, ObjectKind.WALL)]
        rings = [spec.boundary]
        obj = n_b
        for ring in spec.obstacles:
            segs.append(ring_segments(ring, free_on_left=False))
            seg_obj.append(np.full(len(ring), obj))
            kinds.append([ObjectKind.OBSTACLE])
            rings.append(ring)
            obj += 1
        n_static_segs = int(sum(len(s) for s in segs))
        n_static_rings = len(rings)
        for m in spec.moving_obstacles:
            start = (0.0, 0.0) if m.trajectory is None else m.trajectory[0]
            ring = regular_polygon(start[0], start[1], m.radius_m, m.sides)
            segs.append(ring_segments(ring, free_on_left=False))
            seg_obj.append(np.full(m.sides, obj))
            kinds.append([ObjectKind.USER if m.motion == "user" else ObjectKind.MOVING])
            rings.append(ring)
            obj += 1
        off = np.zeros(len(rings) + 1, dtype=np.int64)
        off[1:] = np.cumsum([len(r) for r in rings])
        set_ = object.__setattr__
        set_(self, "segs", _readonly(np.vstack(segs).astype(np.float64)))
        set_(self, "seg_obj", _readonly(np.concatenate(seg_obj).astype(np.int64)))
        set_(self, "obj_kind", _readonly(np.concatenate(kinds).astype(np.int64)))
        set_(self, "ring_xy", _readonly(np.vstack(rings).astype(np.float64)))
        set_(self, "ring_off", _readonly(off))
        set_(self, "n_static_segs", n_static_segs)
        set_(self, "n_static_rings", n_static_rings)

    # --- plain geometry ------------------------------------------------------------------------
    @property
    def boundary(self) -> np.ndarray:
        return self.spec.boundary

    @property
    def obstacles(self) -> tuple[np.ndarray, ...]:
        return self.spec.obstacles

    @property
    def moving_obstacles(self) -> tuple[MovingObstacleSpec, ...]:
        return self.spec.moving_obstacles

    @property
    def n_segs(self) -> int:
        return len(self.segs)

    @property
    def n_rings(self) -> int:
        return len(self.ring_off) - 1

    @property
    def n_objects(self) -> int:
        return len(self.obj_kind)

    @property
    def n_static_edges(self) -> int:
        """Edges of the boundary and the static obstacles."""
        return self.n_static_segs

    @cached_property
    def boundary_polygon(self) -> Polygon:
        return Polygon(self.spec.boundary)

    @cached_property
    def obstacle_polygons(self) -> tuple[Polygon, ...]:
        return tuple(Polygon(r) for r in self.spec.obstacles)

    @cached_property
    def free_space(self):
        """Boundary minus the static obstacles, as a prepared shapely geometry."""
        geom = self.boundary_polygon
        if self.obstacle_polygons:
            geom = geom.difference(shapely.union_all(self.obstacle_polygons))
        shapely.prepare(geom)
        return geom

    @cached_property
    def solid_pieces(self) -> tuple[np.ndarray, ...]:
        """The solid around the free space as convex pieces, (3, 2) triangles with the rings'
        own vertices: every static obstacle, and a frame from the boundary out to a box
        :data:`SOLID_FRAME_M` or ten times the room's size (the larger) beyond it. pymunk's static
        body holds them (:mod:`walker.simulation.physics`), so a user whose centre is inside an
        obstacle or beyond a wall is in contact (docs/model.md#contact-truth)."""
        return tuple(piece for piece, _ in self._solid_pieces)

    @cached_property
    def solid_piece_objects(self) -> tuple[int, ...]:
        """The proximity object of each of :attr:`solid_pieces`: the obstacle's index (as in
        :attr:`seg_obj`), or -1 for the frame outside the boundary."""
        return tuple(obj for _, obj in self._solid_pieces)

    @cached_property
    def _solid_pieces(self) -> tuple[tuple[np.ndarray, int], ...]:
        x0, y0, x1, y1 = self.bounds
        pad = max(SOLID_FRAME_M, 10.0 * max(x1 - x0, y1 - y0))
        frame = Polygon(shapely.box(x0 - pad, y0 - pad, x1 + pad, y1 + pad).exterior.coords,
                        [self.spec.boundary])
        n_b = len(self.spec.boundary)
        pieces = []
        for obj, solid in enumerate((frame, *self.obstacle_polygons), start=n_b - 1):
            for tri in shapely.constrained_delaunay_triangles(solid).geoms:
                if tri.area > 0.0:
                    xy = _readonly(np.asarray(tri.exterior.coords[:3], dtype=np.float64))
                    pieces.append((xy, -1 if obj == n_b - 1 else obj))
        return tuple(pieces)

    def describe_object(self, obj: int) -> str:
        """A proximity object (an index of :attr:`obj_kind`, or -1 for the outside of the
        boundary) in words, counting from 1 as the world file's default names do:
        ``"wall 3 (4, -3)-(4, 3)"``, ``"obstacle 1"``, ``"obstacle 'pillar'"``,
        ``"moving obstacle 2 'cart'"``, ``"user body 1"``."""
        n_b, n_obs = len(self.spec.boundary), len(self.spec.obstacles)
        if obj == -1:
            return "the outside of the boundary"
        if not 0 <= obj < self.n_objects:
            raise ValueError(f"no object {obj} in this environment (0 .. {self.n_objects - 1})")
        if obj < n_b:
            b = self.spec.boundary
            (ax, ay), (bx, by) = b[obj], b[(obj + 1) % n_b]
            return f"wall {obj + 1} ({ax:g}, {ay:g})-({bx:g}, {by:g})"
        if obj < n_b + n_obs:
            j = obj - n_b
            names = self.spec.obstacle_names
            name = names[j] if j < len(names) else ""
            default = f"obstacle {j + 1}"
            return default if name in ("", default) else f"obstacle {name!r}"
        j = obj - n_b - n_obs
        m = self.spec.moving_obstacles[j]
        if m.motion == "user":
            return m.name or "another user's body"
        return f"moving obstacle {j + 1}" + (f" {m.name!r}" if m.name else "")

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(min_x, min_y, max_x, max_y) of the boundary."""
        b = self.spec.boundary
        return float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 0].max()), float(b[:, 1].max())

    @property
    def bbox_center(self) -> tuple[float, float]:
        x0, y0, x1, y1 = self.bounds
        return (0.5 * (x0 + x1), 0.5 * (y0 + y1))

    @cached_property
    def center(self) -> tuple[float, float]:
        """The room's centre for steering and resets toward a centre (S2C, MR2C).

        The world file's ``center`` if it gives one, else the centre of the largest circle that
        fits in the free space (shapely's ``maximum_inscribed_circle``, to the millimetre): a
        point of the free space as far from every wall and obstacle as possible, also in
        non-convex rooms, rooms off the origin and rooms with an obstacle on their bounding-box
        centre (docs/model.md#center).
        """
        if self.spec.center is not None:
            return (float(self.spec.center[0]), float(self.spec.center[1]))
        line = shapely.maximum_inscribed_circle(self.free_space, CENTER_TOLERANCE_M)
        x, y = line.coords[0]
        # to the millimetre: the centre of a symmetric room is then exact, e.g. (0, 0)
        return (round(float(x), 3) + 0.0, round(float(y), 3) + 0.0)

    def named_center(self, choice: str) -> tuple[float, float]:
        """The point named by one of :data:`CENTER_CHOICES`."""
        if choice == "room":
            return self.center
        if choice == "origin":
            return (0.0, 0.0)
        if choice == "bbox":
            return self.bbox_center
        raise ValueError(f"unknown centre {choice!r}; expected one of {CENTER_CHOICES}")

    def with_users(self, others: int, radius_m: float) -> Environment:
        """This environment plus ``others`` user bodies (moving obstacles of motion ``"user"``,
        appended after the moving obstacles), for a trial of ``others + 1`` users."""
        from dataclasses import replace

        from walker.defaults import USER_BODY_SIDES

        if others == 0:
            return self
        bodies = tuple(MovingObstacleSpec(radius_m=radius_m, sides=USER_BODY_SIDES,
                                          motion="user", name=f"user body {k + 1}")
                       for k in range(others))
        return Environment(replace(self.spec, moving_obstacles=self.spec.moving_obstacles + bodies))

    @cached_property
    def n_users_bodies(self) -> int:
        """How many of the moving obstacles are other users' bodies (they come last)."""
        return sum(m.motion == "user" for m in self.moving_obstacles)

    # --- per-slot working copies for the batched loop ------------------------------------------
    def slot_arrays(self, n_slots: int) -> tuple[np.ndarray, np.ndarray]:
        """Writable per-slot copies of ``segs`` (B, M, 4) and ``ring_xy`` (B, R, 2).

        Only environments with moving obstacles need distinct copies; the static part is shared
        content.
        """
        segs = np.repeat(self.segs[None, :, :], n_slots, axis=0)
        rings = np.repeat(self.ring_xy[None, :, :], n_slots, axis=0)
        return segs, rings

    @cached_property
    def moving_radii(self) -> np.ndarray:
        return _readonly(np.array([m.radius_m for m in self.moving_obstacles], dtype=np.float64))

    @cached_property
    def moving_sides(self) -> np.ndarray:
        return _readonly(np.array([m.sides for m in self.moving_obstacles], dtype=np.int64))


@njit(cache=True)
def unit_polygon(n: int, unit: np.ndarray) -> None:
    """The unit vertices of a regular n-gon into ``unit[:n]``: vertex j at angle 2πj/n (vertex 0
    on +x), counter-clockwise."""
    for j in range(n):
        a = 2.0 * math.pi * j / n
        unit[j, 0] = math.cos(a)
        unit[j, 1] = math.sin(a)


@njit(cache=True)
def place_polygon(segs: np.ndarray, ring_xy: np.ndarray, cx: float, cy: float, r: float,
                  unit: np.ndarray, n: int, s: int, v: int) -> None:
    """One moving obstacle's polygon (one slot): the ring ``ring_xy[v:v+n]`` around (cx, cy) of
    radius r from :func:`unit_polygon`'s vertices, and its edges ``segs[s:s+n]`` clockwise, so
    free space stays on their left (edge j from vertex (n-j) % n to n-j-1)."""
    for j in range(n):
        ring_xy[v + j, 0] = cx + r * unit[j, 0]
        ring_xy[v + j, 1] = cy + r * unit[j, 1]
    for j in range(n):
        i0 = v + (n - j) % n
        i1 = v + n - j - 1
        segs[s + j, 0] = ring_xy[i0, 0]
        segs[s + j, 1] = ring_xy[i0, 1]
        segs[s + j, 2] = ring_xy[i1, 0]
        segs[s + j, 3] = ring_xy[i1, 1]


@njit(cache=True)
def place_moving_obstacles(
    segs: np.ndarray,
    ring_xy: np.ndarray,
    centres: np.ndarray,
    radii: np.ndarray,
    sides: np.ndarray,
    n_static_segs: int,
    n_static_ring_vertices: int,
) -> None:
    """Rewrite the moving obstacles' rings and edges (one slot) for centres (K, 2)
    (:func:`place_polygon` each)."""
    if centres.shape[0] == 0:
        return
    unit = np.empty((int(sides.max()), 2))
    s = n_static_segs
    v = n_static_ring_vertices
    for k in range(centres.shape[0]):
        n = sides[k]
        unit_polygon(n, unit)
        place_polygon(segs, ring_xy, centres[k, 0], centres[k, 1], radii[k], unit, n, s, v)
        s += n
        v += n


def _complete_path(path: PathSpec) -> PathSpec:
    """``path`` with every parameter of its model (defaults filled in, values checked)."""
    from walker.defaults import PATH_MODEL_PARAMS
    from walker.errors import ConfigError, suggest
    from walker.params import resolve_params

    if path.model not in PATH_MODEL_PARAMS:
        raise ConfigError(f"unknown path model {path.model!r}{suggest(path.model, PATH_MODEL_PARAMS)}")
    params = resolve_params(PATH_MODEL_PARAMS[path.model], path.params,
                            owner=f"path model {path.model!r}")
    if dict(path.params) != params:
        path = dataclasses.replace(path, params=MappingProxyType(params))
    if path.model in ("file", "replay") and path.recorded is None:  # built without the loader
        from walker.files.worldcheck import read_xy_csv, read_xyt_csv

        if path.model == "file":
            recorded = read_xy_csv(str(params["file"]))
        else:
            xy, t = read_xyt_csv(str(params["file"]))
            recorded = frozen_array(np.column_stack([xy, t]), shape_tail=(3,))
        path = dataclasses.replace(path, recorded=recorded)
    return path


@dataclass(frozen=True, eq=False)
class World:
    """A physical and a virtual environment, the user, the path model and controller settings.

    Build one with :func:`walker.load_world` (from YAML) or directly from specs.
    """

    physical: Environment
    virtual: Environment
    user: UserSpec = field(default_factory=UserSpec)
    path: PathSpec = field(default_factory=PathSpec)
    controllers: Mapping[str, ControllerSetting] = field(
        default_factory=lambda: MappingProxyType({})
    )
    resets: Mapping[str, ResetSetting] = field(default_factory=lambda: MappingProxyType({}))
    rules: SimulationRules = field(default_factory=SimulationRules)
    name: str = "world"
    source: Path | None = None
    description: str = ""

    def __post_init__(self) -> None:
        # a world built from specs gets the path model's defaults and checks, as a file does
        object.__setattr__(self, "path", _complete_path(self.path))

    @classmethod
    def from_specs(
        cls,
        physical: EnvironmentSpec,
        virtual: EnvironmentSpec,
        **kwargs,
    ) -> World:
        return cls(physical=Environment(physical), virtual=Environment(virtual), **kwargs)

    @property
    def virtual_moving_hidden(self) -> bool:
        """Do the virtual moving obstacles lack geometry for controllers, reset policies and
        pictures? (ORCA path parameter ``obstacle_geometry: none``, the authors' Exp 4,
        docs/differences.md#exp4-geometry.)"""
        return (self.path.model == "orca"
                and self.path.params.get("obstacle_geometry", "polygon") == "none")

    @property
    def label(self) -> str:
        """Short name used in result tables (the file stem, or ``name``)."""
        return self.source.stem if self.source is not None else self.name
