"""Environments of world files (``physical``, ``virtual``) and the environment files they include.

:class:`EnvironmentReader` adds to :class:`~walker.files.worldcheck.GeometryReader` the schema of
one environment (``boundary``, ``obstacles`` with their round ``circle:`` form, ``center``,
``moving_obstacles`` and their trajectories) and the ``include:`` of environment files, whose
mistakes name the included file, its line and the key as written there
(docs/world-format.md#environment-files). :mod:`walker.files.worldfile` builds the rest of the
world-file schema (user, path, simulation, controllers, resets) on it and re-exports the names
below.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon

from walker.defaults import MOVING_OBSTACLE_SIDES
from walker.errors import WorldError
from walker.files.reading import read_named
from walker.files.worldcheck import (
    COORDINATE_LIMIT_M,
    MAX_TRAJECTORY_FRAMES,
    GeometryReader,
    sample_polyline,
)
from walker.files.yamlfile import MAX_FILE_BYTES, Node, Reader, decode, describe, parse_tree, show
from walker.params import Param
from walker.types import EnvironmentSpec, MovingObstacleSpec, PathSpec, UserSpec, frozen_array
from walker.world import regular_polygon

__all__ = [
    "EnvironmentReader",
    "read_environment_tree",
    "is_environment_file",
    "included_files",
    "environment_check",
    "SCHEMA_VERSION",
    "MAX_INCLUDE_DEPTH",
    "MAX_MOVING_FRAMES",
    "MOVING_OBSTACLE_PARAMS",
    "CIRCLE_PARAMS",
]

SCHEMA_VERSION = 1
"""The schema of world files and of the environment files they include."""
MAX_MOVING_FRAMES = 2_000_000
"""Most moving obstacles (copies included) × frames of the longest trajectory, per environment."""
MAX_INCLUDE_DEPTH = 8
"""Most environment files one ``include`` may chain through (a file that includes a file ...)."""

MOVING_OBSTACLE_PARAMS: dict[str, Param] = {
    p.name: p
    for p in (
        Param(name="radius_m", default=0.5, kind=float, low=0.0, low_open=True, unit="m",
              cite="docs/model.md#moving-obstacles (Exp 4: 0.5 m)",
              doc="radius of the moving circle (required)"),
        Param(name="sides", default=MOVING_OBSTACLE_SIDES, kind=int, low=3, high=256,
              cite="docs/model.md#moving-obstacles (the authors' 8-gon)",
              doc="sides of the polygon drawn for it"),
        Param(name="count", default=1, kind=int, low=1, high=1000, cite="walker",
              doc="replicate this entry (names get -1, -2, ...)"),
        Param(name="motion", default="trajectory", kind=str,
              choices=("orca", "trajectory", "waypoints"), cite="docs/model.md#moving-obstacles",
              doc="how it moves (required)"),
        Param(name="speed_mps", default=1.0, kind=float, low=0.0, low_open=True, high=100.0,
              unit="m/s", cite="walker", doc="walking speed along 'waypoints'"),
        Param(name="loop", default=False, kind=bool, cite="walker (the authors hold the last "
              "point, docs/model.md#moving-obstacles)",
              doc="start over (trajectory) or ping-pong (waypoints)"),
    )
}
CIRCLE_PARAMS = {
    p.name: p
    for p in (
        Param(name="radius_m", default=0.5, kind=float, low=1e-6, high=COORDINATE_LIMIT_M,
              unit="m", cite="walker: docs/world-format.md#round-obstacles",
              doc="radius of the round obstacle (the polygon contains the circle)"),
        Param(name="sides", default=32, kind=int, low=3, high=256,
              cite="walker: docs/world-format.md#round-obstacles",
              doc="sides of the polygon around it"),
    )
}
"""The numbers of a static obstacle's ``circle:`` (all required; docs/world-format.md)."""
_MOTION_ONLY = {  # key -> the motions it belongs to
    "trajectory": ("trajectory",),
    "waypoints": ("waypoints",),
    "speed_mps": ("waypoints",),
    "loop": ("trajectory", "waypoints"),
}
_MOTION_NEEDS = {"orca": (), "trajectory": ("trajectory",), "waypoints": ("waypoints", "speed_mps")}
_MOVING_KEYS = ("name", *MOVING_OBSTACLE_PARAMS, "trajectory", "waypoints")
_ENV_KEYS = ("boundary", "obstacles", "moving_obstacles", "center")
_ENV_FILE_KEYS = ("schema", "name", "description", "environment")
_OBSTACLE = "a list of [x, y] vertices or a mapping {name, vertices} or {name, circle}"
_CHECK = "<check of "  # the source name of load_environment's one-environment world


@dataclass(frozen=True, slots=True)
class _Included:
    """Where a node of an included environment file was written."""

    src: str  # the environment file
    base_dir: Path  # its folder (relative trajectory files resolve against it)
    via: str  # "FILE:LINE KEY.include" of the include that brought it in
    role: str  # "physical" or "virtual": the key path prefix it stands for in the world


class EnvironmentReader(GeometryReader):
    """The schema of one environment (``physical`` or ``virtual``) and of environment files."""

    def __init__(self, src: str | None, base_dir: Path | None) -> None:
        super().__init__(src, base_dir)
        self._included: dict[int, _Included] = {}  # id(node) -> where it was written
        self._trees: list[Node] = []  # the included trees (their ids must stay unique)
        self.includes: list[Path] = []
        """The environment files this world includes, in the order they were read."""

    # --- environment files (docs/world-format.md#environment-files) -----------------------------
    def fail(self, node: Node | None, key: str | None, reason: str):
        inc = None if node is None else self._included.get(id(node))
        if inc is None:
            return super().fail(node, key, reason)
        if key and (key == inc.role or key.startswith((inc.role + ".", inc.role + "["))):
            key = "environment" + key[len(inc.role):]
        raise WorldError(reason if len(reason) > 400 or not inc.via
                         else f"{reason} (included by {inc.via})",
                         path=inc.src, line=node.line, key=key) from None

    def origin(self, node: Node, key: str) -> str:
        inc = self._included.get(id(node))
        return super().origin(node, key) if inc is None else f"{inc.src}:{node.line} {key}"

    def path_file(self, node: Node, key: str, what: str):
        inc = self._included.get(id(node))
        if inc is None:
            return super().path_file(node, key, what)
        saved, self.base_dir = self.base_dir, inc.base_dir  # relative to the included file
        try:
            return super().path_file(node, key, what)
        finally:
            self.base_dir = saved

    def _where(self, node: Node, key: str) -> tuple[str, Path | None, str]:
        """(file, folder, key path as written there) of a node."""
        inc = self._included.get(id(node))
        if inc is None:
            return self.src or "<world>", self.base_dir, key
        written = "environment" + key[len(inc.role):] if key.startswith(inc.role) else key
        return inc.src, inc.base_dir, written

    def resolve_include(self, node: Node, key: str, chain: tuple[Path, ...] = ()) -> Node:
        """The environment mapping at ``node`` with its ``include:`` replaced by the included
        file's ``environment`` mapping; keys written beside ``include`` replace the included ones.
        """
        if node.kind != "map" or "include" not in node.keys:
            return node
        m = self.mapping(node, key, (*_ENV_KEYS, "include"))
        inode = m["include"][1]
        ikey = f"{key}.include"
        src, base, written = self._where(inode, ikey)
        rel = self.string(inode, ikey, "an environment file name")
        p = Path(rel)
        if not p.is_absolute():
            if base is None:
                self.fail(inode, ikey, f"relative path {show(rel)} needs a base directory; use "
                          "load_world(path) or loads_world(..., base_dir=...)")
            p = base / p
        p = Path(os.path.abspath(p))
        here = Path(os.path.abspath(src)) if src != "<world>" else None
        chain = chain or ((here,) if here is not None else ())
        if p in chain:
            names = " -> ".join(q.name for q in (*chain[chain.index(p):], p))
            self.fail(inode, ikey, f"environment file {show(rel)} includes itself ({names}); "
                      "expected files that do not include each other in a cycle")
        if len(chain) > MAX_INCLUDE_DEPTH:
            self.fail(inode, ikey, f"includes are nested more than {MAX_INCLUDE_DEPTH} files deep")
        try:
            found = read_named(p, MAX_FILE_BYTES)
        except (OSError, ValueError) as e:
            reason = getattr(e, "strerror", None) or str(e)
            self.fail(inode, ikey, f"cannot read environment file {show(rel)} ({p}): {reason}")
        if found.kind != "file":
            self.fail(inode, ikey, f"environment file {show(rel)} ({p}) is not a regular file")
        if found.size > MAX_FILE_BYTES:
            self.fail(inode, ikey, f"environment file {show(rel)} is {found.size} bytes; "
                      f"expected at most {MAX_FILE_BYTES}")
        data = found.data
        self.includes.append(p)
        self.files_read.append(p)  # a remote worker needs it too (walker.files.bundle)
        via = "" if src.startswith(_CHECK) else f"{src}:{inode.line} {written}"
        shown = os.path.relpath(p)
        shown = str(p) if shown.startswith("..") else shown
        try:
            env = read_environment_tree(data, shown)
        except WorldError as e:
            if not via:
                raise
            raise WorldError(f"{e.reason} (included by {via})", path=e.path, line=e.line,
                             key=e.key) from None
        role = key.split(".", 1)[0].split("[", 1)[0]
        role = next((r.role for r in (self._included.get(id(node)),) if r is not None), role)
        info = _Included(src=shown, base_dir=p.parent, via=via, role=role)
        self._trees.append(env)
        stack = [env]
        while stack:
            n = stack.pop()
            self._included[id(n)] = info
            if n.items:
                stack += n.items
            if n.keys:
                for kn, vn in n.keys.values():
                    self._included[id(kn)] = info
                    stack.append(vn)
        env = self.resolve_include(env, role, (*chain, p))
        merged = Node("map", env.line, keys=dict(env.keys))
        self._included[id(merged)] = info
        for k, pair in m.items():
            if k != "include":
                merged.keys[k] = pair
        return merged

    # --- the sections of an environment (docs/world-format.md) ------------------------------------
    def environment(self, knode: Node, node: Node, key: str, user: UserSpec | None,
                    path: PathSpec | None):
        """``(spec, free space)`` of ``physical`` or ``virtual``; None if it had a mistake (the
        checks that need ``user`` and ``path`` are skipped without them)."""
        m = self.mapping(node, key, _ENV_KEYS, required=("boundary",))
        with self.branch() as outline:
            boundary = self.ring(m["boundary"][1], f"{key}.boundary")
        rings, names, polys, where = [], [], [], []
        parts = [outline]
        if "obstacles" in m:
            with self.branch() as part:
                items = self.seq(m["obstacles"][1], f"{key}.obstacles", f"obstacles (each "
                                 f"{_OBSTACLE})")
            parts.append(part)
            seen: dict[str, str] = {}
            for i, item in enumerate(items if part.ok else ()):
                okey = f"{key}.obstacles[{i}]"
                with self.branch() as part:
                    name, ring = self.obstacle(item, okey, f"obstacle {i + 1}")
                    if name in seen:
                        self.fail(item, okey, f"duplicate obstacle name {show(name)} (also "
                                  f"{seen[name]})")
                    seen[name] = okey
                    rings.append(ring)
                    polys.append(Polygon(ring))
                    names.append(name)
                    where.append((item, okey))
                parts.append(part)
        self.settle(outline)
        bpoly = Polygon(boundary)
        with self.branch() as part:
            self.check_obstacles(key, bpoly, polys, names, where)
        self.settle(*parts, part)  # the free space below needs every obstacle right
        free = bpoly.difference(shapely.union_all(polys)) if polys else bpoly
        shapely.prepare(free)
        if user is not None:
            with self.branch() as fits:
                self.check_fit(knode, key, bpoly, free, user)
            parts.append(fits)
        center = None
        if "center" in m:
            with self.branch() as part:
                center = self.center(m["center"][1], key, free)
            parts.append(part)
        moving = ()
        if "moving_obstacles" in m and user is not None and path is not None and fits.ok:
            with self.branch() as part:
                moving = self.moving(m["moving_obstacles"][1], key, free, user, path.model)
            parts.append(part)
        self.settle(*parts)
        spec = EnvironmentSpec(boundary=frozen_array(boundary),
                               obstacles=tuple(frozen_array(r) for r in rings),
                               moving_obstacles=moving, obstacle_names=tuple(names),
                               center=center)
        return spec, free

    def obstacle(self, item: Node, key: str, name: str) -> tuple[str, np.ndarray]:
        """A static obstacle's name (``name`` if it has none) and counter-clockwise ring."""
        if item.kind == "seq":
            return name, self.ring(item, key)
        if item.kind != "map":
            self.fail(item, key, f"expected an obstacle ({_OBSTACLE}), got {describe(item)}")
        m = self.mapping(item, key, ("name", "vertices", "circle"))
        if "vertices" not in m and "circle" not in m:
            self.fail(item, key, "missing required key 'vertices' (or 'circle', for a round "
                      "obstacle)")
        if "vertices" in m and "circle" in m:
            self.fail(item, key, "expected 'vertices' or 'circle', not both")
        with self.branch() as named:
            if "name" in m:
                name = self.string(m["name"][1], f"{key}.name")
        shape = "vertices" if "vertices" in m else "circle"
        read = self.ring if shape == "vertices" else self.circle
        ring = read(m[shape][1], f"{key}.{shape}")
        self.settle(named)
        return name, ring

    def circle(self, node: Node, key: str) -> np.ndarray:
        """``{center: [x, y], radius_m: r, sides: n}``: the regular n-gon around the circle,
        counter-clockwise, vertex i at angle 2πi/n from +x and r / cos(π/n) from the centre (the
        circle is inscribed: its edges touch the circle, so the polygon contains it)."""
        m = self.mapping(node, key, ("center", *CIRCLE_PARAMS), required=("center",
                                                                             *CIRCLE_PARAMS))
        with self.branch() as part:
            center = self.point(m["center"][1], f"{key}.center")
        v = self.params(CIRCLE_PARAMS, m, key)
        self.settle(part)
        n = v["sides"]
        return regular_polygon(*center, v["radius_m"] / math.cos(math.pi / n), n)

    def center(self, node: Node, env: str, free) -> tuple[float, float]:
        """``center: [x, y]``: a point of the free space (not on or inside a wall or obstacle)."""
        key = f"{env}.center"
        if env != "physical":
            self.fail(node, key, "only the physical environment has a centre (S2C and MR2C steer "
                      "the physical user toward it)")
        x, y = self.point(node, key)
        if not shapely.contains_xy(free, x, y):
            self.fail(node, key, f"centre ({x:g}, {y:g}) is not in the free space (expected "
                      "inside physical.boundary and outside every obstacle)")
        return (x, y)

    def moving(self, node: Node, env: str, free, user: UserSpec, model: str):
        out: list[MovingObstacleSpec] = []
        used: dict[str, str] = {}
        longest = 0  # frames of the longest trajectory so far
        for i, item in enumerate(self.seq(node, f"{env}.moving_obstacles", "moving obstacles")):
            k = f"{env}.moving_obstacles[{i}]"
            with self.branch():
                m = self.mapping(item, k, _MOVING_KEYS, required=("radius_m", "motion"))
                v = {n: p.default for n, p in MOVING_OBSTACLE_PARAMS.items()}
                v |= self.params(MOVING_OBSTACLE_PARAMS, m, k)
                with self.branch() as keys:
                    for n, (knode, _) in m.items():
                        if n in _MOTION_ONLY and v["motion"] not in _MOTION_ONLY[n]:
                            self.note(knode, f"{k}.{n}", f"{n!r} is not used with motion "
                                      f"{v['motion']!r} (only with motion "
                                      f"{' or '.join(map(repr, _MOTION_ONLY[n]))})")
                    for n in _MOTION_NEEDS[v["motion"]]:
                        if n not in m:
                            self.note(item, k, f"missing required key {n!r} (needed by motion "
                                      f"{v['motion']!r})")
                self.settle(keys)
                traj = self.trajectory(m, k, v, env, free, user, model)
                if traj is not None:
                    traj = frozen_array(traj)  # one read-only array, shared by the copies of count
                    longest = max(longest, len(traj))
                n = len(out) + v["count"]
                if n * longest > MAX_MOVING_FRAMES:  # the simulator pads every track to the longest
                    cnode, ckey = (m["count"][1], f"{k}.count") if "count" in m else (item, k)
                    self.fail(cnode, ckey, f"{n} moving obstacles in {env} with trajectories of up "
                              f"to {longest} frames make {n * longest} frames (obstacles × "
                              f"longest trajectory); expected at most {MAX_MOVING_FRAMES}: fewer "
                              "obstacles (count) or shorter trajectories")
                base = self.string(m["name"][1], f"{k}.name") if "name" in m else ""
                for c in range(1, v["count"] + 1):
                    if base:
                        name = base if v["count"] == 1 else f"{base}-{c}"
                    else:
                        name = f"moving obstacle {len(out) + 1}"
                    if name in used:
                        self.fail(m["name"][1] if "name" in m else item, k, f"duplicate moving "
                                  f"obstacle name {show(name)} (also {used[name]})")
                    used[name] = k
                    out.append(MovingObstacleSpec(
                        radius_m=v["radius_m"], sides=v["sides"],
                        motion="orca" if traj is None else "trajectory",
                        trajectory=traj,
                        loop=traj is not None and v["loop"], name=name))
        return tuple(out)

    def trajectory(self, m: dict, k: str, v: dict, env: str, free, user: UserSpec,
                   model: str) -> np.ndarray | None:
        """The per-frame positions of one moving obstacle (None for ORCA), checked."""
        r, walls = v["radius_m"], free.boundary
        if v["motion"] == "orca":
            mnode = m["motion"][1]
            if env != "virtual":
                self.fail(mnode, f"{k}.motion", "motion 'orca' is only allowed in virtual (the "
                          "ORCA path model moves virtual obstacles with the user); use motion "
                          "'trajectory' or 'waypoints' here")
            if model != "orca":
                self.fail(mnode, f"{k}.motion", "motion 'orca' needs path.model: orca, got "
                          f"path.model: {model!r}")
            if free.buffer(-r).is_empty:
                self.fail(m["radius_m"][1], f"{k}.radius_m", f"a circle of radius {r:g} m fits "
                          f"nowhere in the free space of {env}")
            return None
        if v["motion"] == "trajectory":
            tnode = m["trajectory"][1]
            _, traj, rows = self.path_file(tnode, f"{k}.trajectory", "trajectory file")
            bad = self.first_bad(traj, free, walls, r)
            if bad is not None:
                self.fail(tnode, f"{k}.trajectory", f"trajectory file {show(tnode.text)} row "
                          f"{rows[bad[0]]}: point {bad[1]}")
            return traj
        wnode = m["waypoints"][1]
        pts = self.points(wnode, f"{k}.waypoints", 2, "a polyline")
        self.check_legs(pts, free, walls, r, wnode, f"{k}.waypoints")
        step = v["speed_mps"] * user.timestep_s
        frames = float(np.hypot(*np.diff(pts, axis=0).T).sum()) / step
        if frames * (2 if v["loop"] else 1) > MAX_TRAJECTORY_FRAMES:
            self.fail(m["speed_mps"][1], f"{k}.speed_mps", f"walking the waypoints at "
                      f"{v['speed_mps']:g} m/s takes more than {MAX_TRAJECTORY_FRAMES} frames; "
                      "expected a shorter polyline or a higher speed")
        return sample_polyline(pts, step, v["loop"])


# --- environment files ---------------------------------------------------------------------------
def read_environment_tree(data: bytes, src: str) -> Node:
    """The ``environment`` mapping of an environment file's bytes, its top level checked.

    An environment file is YAML with ``schema: 1``, an optional ``name`` and ``description``, and
    ``environment:``, a mapping with the keys of a world's ``physical`` or ``virtual``
    (docs/world-format.md#environment-files). The mapping's own keys are checked where it is
    used, as those of the world's environment.
    """
    root = parse_tree(decode(data, src), src)
    r = Reader(src, None)
    if root is None:
        r.fail(None, None, "the file is empty; expected an environment file ('schema: 1' and "
               "'environment')")
    top = r.top_mapping(root, _ENV_FILE_KEYS, "an environment file", "schema, environment")
    if "schema" not in top:
        r.fail(root, None, f"missing required key 'schema' (expected 'schema: {SCHEMA_VERSION}')")
    snode = top["schema"][1]
    v = r.scalar(snode, "schema") if snode.kind == "scalar" else None
    if v != SCHEMA_VERSION or isinstance(v, bool):
        got = describe(snode) if v is None or isinstance(v, bool) else show(v)
        r.fail(snode, "schema", f"unsupported schema version {got}; expected {SCHEMA_VERSION} "
               "(the only version this walker reads)")
    r.mapping(root, "", _ENV_FILE_KEYS, required=("environment",))
    for k in ("name", "description"):
        if k in top:
            r.string(top[k][1], k, empty=k == "description")
    env = top["environment"][1]
    if env.kind != "map":
        r.fail(env, "environment", f"expected a mapping (boundary, obstacles, moving_obstacles, "
               f"center, include), got {describe(env)}")
    return env


def environment_check(source: str | os.PathLike) -> tuple[str, str, Path]:
    """``(text, source name, base directory)`` of the one-environment world that checks the
    environment file ``source`` as a physical environment
    (:func:`walker.files.worldfile.load_environment`): the virtual side is a 10 × 10 m empty room,
    and the errors name the environment file alone (no "included by")."""
    p = Path(os.path.abspath(source))
    text = (f"schema: 1\nphysical: {{include: {json.dumps(str(p))}}}\n"
            "virtual: {boundary: [[0, 0], [10, 0], [10, 10], [0, 10]]}\n")
    return text, f"{_CHECK}{p.name}>", p.parent


def is_environment_file(path: str | os.PathLike) -> bool:
    """Is ``path`` an environment file (a YAML mapping with an ``environment`` key, no ``physical``)?"""
    try:
        p = Path(path)
        if not p.is_file() or p.stat().st_size > MAX_FILE_BYTES:
            return False
        root = parse_tree(decode(p.read_bytes(), str(p)), str(p))
    except (OSError, ValueError):
        return False
    return root is not None and root.kind == "map" and "environment" in root.keys \
        and "physical" not in root.keys


def included_files(path: str | os.PathLike) -> list[Path]:
    """The environment files a world file includes, directly or through other environment
    files, in reading order (for a study's manifest). Files that cannot be read or parsed end the
    search quietly: loading the world reports them."""
    found: list[Path] = []

    def visit(p: Path, keys: tuple[str, ...], depth: int) -> None:
        try:
            root = parse_tree(decode(p.read_bytes(), str(p)), str(p))
        except (OSError, ValueError):
            return
        for k in keys:
            node = root.keys.get(k) if root is not None and root.kind == "map" else None
            inc = node[1].keys.get("include") if node and node[1].kind == "map" else None
            if inc is None or inc[1].kind != "scalar" or depth > MAX_INCLUDE_DEPTH:
                continue
            q = Path(os.path.abspath(p.parent / inc[1].text))
            if q not in found:
                found.append(q)
                visit(q, ("environment",), depth + 1)

    visit(Path(os.path.abspath(path)), ("physical", "virtual"), 0)
    return found
