"""World files: YAML (schema 1) to a validated :class:`~walker.world.World`.

Raw YAML is seen only at this boundary: :mod:`walker.files.yamlfile` reads it strictly into a tree
of located values, :mod:`walker.files.worldcheck` checks its geometry, :mod:`walker.files.envfile`
reads the environments (and the environment files they include), and this module is the rest of
the schema. Everything it returns is a typed, frozen spec; everything wrong with the input is a
:class:`~walker.errors.WorldError` whose message names the file, the line, the dotted key path and
the reason, with what was expected and what arrived (docs/world-format.md#errors). The format is
documented in ``docs/world-format.md``; the reader's rules (no duplicate keys, anchors, aliases or
unknown tags; at most :data:`MAX_DEPTH` levels and :data:`MAX_NODES` values; ``yes`` is a string)
are in :mod:`walker.files.yamlfile`.

>>> w = loads_world('''
... schema: 1
... physical: {boundary: [[0, 0], [4, 0], [4, 4], [0, 4]]}
... virtual: {boundary: [[0, 0], [0, 9], [9, 9], [9, 0]]}
... ''')
>>> w.virtual.boundary.tolist()[:2]   # clockwise input, normalised to counter-clockwise
[[0.0, 0.0], [9.0, 0.0]]
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType

import numpy as np
import shapely
import shapely.errors

from walker.defaults import OPENRDW_PATH_PARAMS, PATH_MODEL_PARAMS, SIMULATION_PARAMS, USER_PARAMS
from walker.errors import WorldError, suggest
from walker.files.envfile import (
    CIRCLE_PARAMS,
    MAX_INCLUDE_DEPTH,
    MAX_MOVING_FRAMES,
    MOVING_OBSTACLE_PARAMS,
    SCHEMA_VERSION,
    EnvironmentReader,
    environment_check,
    included_files,
    is_environment_file,
    read_environment_tree,
)
from walker.files.reading import read_named
from walker.files.worldcheck import MAX_CSV_BYTES as MAX_CSV_BYTES  # re-exported: tests import it here
from walker.files.worldcheck import MAX_TRAJECTORY_FRAMES, _read_xyt, read_xy_csv
from walker.files.yamlfile import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_NODES,
    Node,
    decode,
    describe,
    parse_tree,
    show,
    too_big,
    tree_from_object,
)
from walker.params import Param, Scalar
from walker.types import (
    ControllerSetting,
    PathSpec,
    Pose,
    ResetSetting,
    SimulationRules,
    StartPose,
    UserSpec,
    frozen_array,
)
from walker.world import World

__all__ = [
    "load_world",
    "loads_world",
    "bundled_world",
    "bundled_worlds",
    "load_environment",
    "is_environment_file",
    "included_files",
    "read_environment_tree",
    "read_xy_csv",
    "SCHEMA_VERSION",
    "MAX_FILE_BYTES",
    "MAX_DEPTH",
    "MAX_NODES",
    "MAX_INCLUDE_DEPTH",
    "MAX_TRAJECTORY_FRAMES",
    "MAX_MOVING_FRAMES",
    "MOVING_OBSTACLE_PARAMS",
    "CIRCLE_PARAMS",
]

_HEADING = Param(name="heading_deg", default=0.0, kind=float, low=-3600.0, high=3600.0,
                 unit="deg", cite="docs/world-format.md#start",
                 doc="a start heading, counter-clockwise from +x")
_PATH_MODEL = Param(name="model", default="waypoints", kind=str, choices=tuple(PATH_MODEL_PARAMS),
                    cite="docs/model.md#paths")
_TOP_KEYS = ("schema", "name", "description", "physical", "virtual", "user", "path",
             "simulation", "controllers", "resets")


# --- the schema ----------------------------------------------------------------------------------
class WorldReader(EnvironmentReader):
    """The world-file schema: one method per section, each returning a typed spec (the
    environments' sections and includes are :class:`~walker.files.envfile.EnvironmentReader`'s)."""

    def world(self, root: Node | None, default_name: str, source: Path | None) -> World:
        """The world of a file's tree; all its independent mistakes are raised as one error."""
        return self.collected(lambda: self._world(root, default_name, source))

    def _world(self, root: Node | None, default_name: str, source: Path | None) -> World:
        if root is None:
            self.fail(None, None, "the file is empty; expected a mapping with 'schema: 1', "
                      "'physical' and 'virtual'")
        top = self.top_mapping(root, _TOP_KEYS, "a world file", "schema, physical, virtual")
        if "schema" not in top:
            self.note(root, None, f"missing required key 'schema' (expected 'schema: "
                      f"{SCHEMA_VERSION}')")
        else:
            snode = top["schema"][1]
            v = self.scalar(snode, "schema") if snode.kind == "scalar" else None
            if not isinstance(v, int) or isinstance(v, bool):
                self.note(snode, "schema", f"expected the integer {SCHEMA_VERSION}, "
                          f"got {describe(snode)}")
            elif v != SCHEMA_VERSION:  # the rest is another format: its keys are not mistakes
                self.problems.clear()
                self.fail(snode, "schema", f"unsupported schema version {v}; expected "
                          f"{SCHEMA_VERSION} (the only version this walker reads)")
        for key in ("physical", "virtual"):
            if key not in top:
                self.note(root, None, f"missing required key {key!r}")
        name = default_name
        if "name" in top:
            with self.branch():
                name = self.string(top["name"][1], "name")
        description = ""
        if "description" in top:
            with self.branch():
                description = self.string(top["description"][1], "description", empty=True)
        user = self.attempt(self.user, top["user"][1] if "user" in top else None)
        got = self.attempt(self.path, top["path"][1] if "path" in top else None)
        path, file_pts = got if got is not None else (None, None)
        envs = {}
        for key in ("physical", "virtual"):
            if key not in top:
                continue
            knode, vnode = top[key]
            with self.branch():
                vnode = self.resolve_include(vnode, key)
                try:
                    env = self.environment(knode, vnode, key, user, path)
                except shapely.errors.ShapelyError as e:  # pragma: no cover - GEOS robustness
                    self.fail(knode, key, f"geometry error: {e}")
                if env is not None:
                    envs[key] = env
        if user is not None and path is not None and len(envs) == 2:
            self.across(top, user, path, file_pts, envs)
        controllers = MappingProxyType({})
        if "controllers" in top:
            controllers = self.attempt(self.controllers, top["controllers"][1])
        resets = MappingProxyType({})
        if "resets" in top:
            resets = self.attempt(self.resets, top["resets"][1])
        rules = self.attempt(self.simulation, top["simulation"][1] if "simulation" in top else None)
        self.halt()
        return World.from_specs(
            envs["physical"][0], envs["virtual"][0], user=user, path=path,
            controllers=controllers, resets=resets, rules=rules, name=name, source=source,
            description=description,
        )

    def across(self, top: dict, user: UserSpec, path: PathSpec, file_pts, envs: dict) -> None:
        """The checks that need the user, the path and both environments (each on its own)."""
        pnode = top.get("path", (None, None))[1]
        vnode = top["virtual"][0]
        free = envs["virtual"][1]
        with self.branch():
            if file_pts is not None and file_pts[0] == "replay":
                self.check_replay(vnode, pnode, free, user, path, *file_pts[1:])
            elif file_pts is not None:
                self.check_path_file(free, *file_pts)
        if path.model == "waypoints":
            with self.branch():
                self.check_leg_room(vnode, pnode, free, user, path)
            if path.params["rng"] == "c_rand":
                with self.branch():
                    self.check_c_rand(pnode, envs)
        if path.model in OPENRDW_PATH_PARAMS:
            with self.branch():
                self.check_openrdw_room(vnode, pnode, free, user, path)
        if path.start:
            with self.branch():
                self.check_starts(pnode, path, envs, user)

    def check_c_rand(self, node: Node, envs: dict) -> None:
        """``path.rng: c_rand`` draws the authors' samplers, which know static geometry only."""
        for key in ("physical", "virtual"):
            if envs[key][0].moving_obstacles:
                rnode = self.mapping(node, "path", None)["rng"][1]
                self.fail(rnode, "path.rng", f"rng 'c_rand' (the authors' C rand() stream) "
                          f"needs environments without moving obstacles; {key} has "
                          f"{len(envs[key][0].moving_obstacles)}; use rng: numpy")

    # --- OpenRDW's paths in a bounded virtual room (docs/model.md#openrdw-paths) ---------------
    def _room_across(self, free, user: UserSpec) -> float:
        """Upper bound on the width of the virtual regions where the user fits."""
        room = free.buffer(-user.trigger_distance_m)
        return max(2.0 * shapely.minimum_bounding_radius(g) for g in getattr(room, "geoms", [room]))

    def _refuse_size(self, vnode, pnode, what: str, across: float, widest: float,
                     user: UserSpec) -> None:
        node, key = vnode, "virtual"
        if pnode is not None and "length_m" in pnode.keys:
            node, key = pnode.keys["length_m"][1], "path.length_m"
        self.fail(node, key, f"the {what} is {across:.3g} m across and cannot fit: the virtual "
                  f"regions where the user fits (at least {user.trigger_distance_m:.2f} m from "
                  f"every wall and obstacle) are at most {widest:.3g} m across; OpenRDW's paths "
                  "assume an open virtual space: expected a larger virtual room (e.g. "
                  "worlds/environments/openrdw-open.yaml) or a shorter path")

    def check_openrdw_room(self, vnode: Node, pnode: Node | None, free, user: UserSpec,
                           path: PathSpec) -> None:
        """Refuse a virtual room in which the path's shape fits nowhere (a necessary test: each
        trial still checks the laid path, docs/model.md#openrdw-paths)."""
        from walker.paths.openrdw import SHAPES, fixed_shape, shape_waypoints
        from walker.types import Pose

        p = path.params
        if fixed_shape(path.model):
            legs, turns = SHAPES[path.model](p, None)
            pts = shape_waypoints(legs, turns, Pose(x_m=0.0, y_m=0.0, heading_rad=0.0))
            across = 2.0 * shapely.minimum_bounding_radius(shapely.multipoints(pts))
            what = f"{path.model.replace('_', ' ')} path ({legs.sum():.0f} m)"
        else:  # random shapes: at least the shortest leg
            across = min(p["min_leg_m"], p["length_m"])
            what = f"shortest leg of the {path.model.replace('_', ' ')} path"
        widest = self._room_across(free, user)
        if across > widest + 1e-9:
            self._refuse_size(vnode, pnode, what, across, widest, user)

    def check_replay(self, vnode: Node, pnode: Node | None, free, user: UserSpec, path: PathSpec,
                     fnode: Node, xy, t, rows) -> None:
        """The recorded walk: its frames within bounds, it moves, and it fits the virtual room."""
        from walker.paths.openrdw import replay_entries

        rel = show(fnode.text)
        frames = (t[-1] - t[0]) / user.timestep_s
        if frames > MAX_TRAJECTORY_FRAMES:
            self.fail(fnode, "path.file", f"recorded walk {rel} lasts {t[-1] - t[0]:g} s: "
                      f"{frames:.0f} frames of {user.timestep_s:g} s; expected at most "
                      f"{MAX_TRAJECTORY_FRAMES}")
        try:
            entries = replay_entries(xy, t, timestep_s=user.timestep_s,
                                     pause_speed_mps=path.params["pause_speed_mps"])
        except ValueError:
            self.fail(fnode, "path.file", f"recorded walk {rel} never moves faster than "
                      f"pause_speed_mps = {path.params['pause_speed_mps']:g} m/s; expected a walk")
        if path.params["placement"] == "recorded":
            inside = shapely.contains_xy(free, xy[:, 0], xy[:, 1])
            if not inside.all():
                i = int(np.argmin(inside))
                self.fail(fnode, "path.file", f"recorded walk {rel} row {rows[i]}: point "
                          f"({xy[i, 0]:.6g}, {xy[i, 1]:.6g}) is not in the virtual free space "
                          "(expected inside virtual.boundary and outside every static obstacle; "
                          "or placement: start)")
            return
        across = 2.0 * shapely.minimum_bounding_radius(shapely.multipoints(entries[:, :2]))
        widest = self._room_across(free, user)
        if across > widest + 1e-9:
            self._refuse_size(vnode, pnode, "recorded walk", across, widest, user)

    def simulation(self, node: Node | None) -> SimulationRules:
        """The ``simulation:`` rules; the whole-body check needs the corner normal and the escape
        (with the line normal or without the escape a user beside a corner can be trapped)."""
        if node is None:
            return SimulationRules()
        m = self.mapping(node, "simulation", SIMULATION_PARAMS)
        v = self.params(SIMULATION_PARAMS, m, "simulation")
        rules = SimulationRules(**v)
        if rules.body:
            for k, ok in (("facing_normal", rules.corner_normal), ("reset_escape", rules.reset_escape)):
                if not ok:
                    self.note(m[k][1], f"simulation.{k}", f"contact 'body' needs facing_normal "
                              "'corner' and reset_escape true (otherwise a user beside a corner "
                              f"can be trapped), got {k}: {show(v[k])}; use contact: centre for "
                              "the authors' rules")
        return rules

    def resets(self, node: Node):
        """``resets:``: parameter overrides per reset policy, checked against its table."""
        from walker.registry import is_import_path, no_imports
        from walker.resets import RESET_POLICIES  # the policies import the engine, not this file

        out: dict[str, ResetSetting] = {}
        with no_imports():  # loading a world runs no code it names (docs/plugins.md#trust)
            named = self.mapping(node, "resets", RESET_POLICIES)
        for name, (knode, vnode) in named.items():
            rk = f"resets.{name}"
            # a module:Class policy's parameters are checked when a run builds it
            table = None if is_import_path(name) else RESET_POLICIES[name].PARAMS
            origin = {"": self.origin(knode, rk)}
            with self.branch():
                pairs = self.mapping(vnode, rk, table)
                if table is None:
                    params = {}
                    for p, (_, pnode) in pairs.items():
                        if pnode.kind != "scalar":
                            self.fail(pnode, f"{rk}.{p}", "expected a scalar (a number, "
                                      f"true/false or a string), got {describe(pnode)}")
                        params[p] = self.scalar(pnode, f"{rk}.{p}")
                else:
                    params = self.params(table, pairs, rk)
                origin |= {p: self.origin(pnode, f"{rk}.{p}") for p, (_, pnode) in pairs.items()}
                out[name] = ResetSetting(name=name, params=MappingProxyType(params),
                                         origin=MappingProxyType(origin))
        return MappingProxyType(out)

    def user(self, node: Node | None) -> UserSpec:
        v = {name: p.default for name, p in USER_PARAMS.items()}
        if node is not None:
            m = self.mapping(node, "user", USER_PARAMS)
            v |= self.params(USER_PARAMS, m, "user")
            per_frame = v["turn_speed_deg_per_s"] * v["timestep_s"]
            if per_frame > 360.0:
                k = "turn_speed_deg_per_s" if "turn_speed_deg_per_s" in m else "timestep_s"
                self.fail(m[k][1], f"user.{k}", f"turn_speed_deg_per_s × timestep_s = "
                          f"{per_frame:g}° per frame; expected at most 360° per frame")
        return UserSpec(radius_m=v["radius_m"], reset_buffer_m=v["reset_buffer_m"],
                        walk_speed_mps=v["walk_speed_mps"],
                        turn_speed_rad_per_s=math.radians(v["turn_speed_deg_per_s"]),
                        timestep_s=v["timestep_s"], count=v["count"])

    def path(self, node: Node | None) -> tuple[PathSpec, tuple | None]:
        if node is None:
            table = PATH_MODEL_PARAMS["waypoints"]
            params = {name: p.default for name, p in table.items()}
            return PathSpec(model="waypoints", params=MappingProxyType(params)), None
        m = self.mapping(node, "path", None)
        model = "waypoints"
        if "model" in m:
            model = self.param(_PATH_MODEL, m["model"][1], "path.model")
        table = PATH_MODEL_PARAMS[model]
        with self.branch() as keys:
            for k, (knode, _) in m.items():
                if k not in ("model", "start") and k not in table:
                    owner = [n for n, t in PATH_MODEL_PARAMS.items() if k in t]
                    hint = (f" ({k!r} is a parameter of path model {owner[0]!r})" if owner
                            else suggest(k, ("model", *table)))
                    self.note(knode, f"path.{k}", f"unknown key {show(k)} for path model "
                              f"{model!r}{hint}")
        with self.branch() as starts:
            start, per_path = self.path_start(m["start"][1]) if "start" in m else ((), False)
        params = {name: p.default for name, p in table.items()}
        params |= self.params(table, m, "path")
        self.settle(keys, starts)
        for lo, hi in (("min_distance_m", "max_distance_m"), ("min_leg_m", "max_leg_m")):
            if lo in params and params[lo] > params[hi]:
                k = lo if lo in m else hi
                self.fail(m[k][1], f"path.{k}", f"expected {lo} <= {hi}, got {lo} = "
                          f"{params[lo]:g} > {hi} = {params[hi]:g}")
        file_pts = None
        if model == "replay":
            if "file" not in m:
                self.fail(node, "path", "missing required key 'file' (path model 'replay' reads "
                          "a recorded walk, x,y,t rows, from a CSV file)")
            fnode = m["file"][1]
            rel = self.string(fnode, "path.file", "a file name")
            resolved = Path(rel)
            if not resolved.is_absolute():
                if self.base_dir is None:
                    self.fail(fnode, "path.file", f"relative path {show(rel)} needs a base "
                              "directory; use load_world(path) or loads_world(..., base_dir=...)")
                resolved = self.base_dir / resolved
            resolved = Path(os.path.abspath(resolved))
            try:
                xy, t, rows = _read_xyt(resolved)
            except ValueError as e:
                self.fail(fnode, "path.file", f"recorded walk {show(rel)} {e}")
            self.files_read.append(resolved)  # a remote worker needs it too
            params["file"] = str(resolved)
            file_pts = ("replay", fnode, xy, t, rows)
        if model == "file":
            if "file" not in m:
                self.fail(node, "path", "missing required key 'file' (path model 'file' reads "
                          "x,y waypoints from a CSV file)")
            fnode = m["file"][1]
            resolved, pts, rows = self.path_file(fnode, "path.file", "path file")
            params["file"] = str(resolved)
            file_pts = (fnode, pts, rows)
        recorded = None
        if file_pts is not None and file_pts[0] == "replay":
            recorded = frozen_array(np.column_stack([file_pts[2], file_pts[3]]), shape_tail=(3,))
        elif file_pts is not None:
            recorded = frozen_array(file_pts[1])
        return (PathSpec(model=model, params=MappingProxyType(params), start=start,
                         per_path=per_path, recorded=recorded), file_pts)

    def path_start(self, node: Node) -> tuple[tuple[StartPose, ...], bool]:
        """``path.start``: a mapping ``{physical: [x, y, heading_deg], virtual: [...]}`` for
        every path, or a list of them, one per path (docs/world-format.md#start)."""
        items = [node] if node.kind == "map" else self.seq(
            node, "path.start", "start poses ({physical: [x, y, heading_deg], virtual: [...]})")
        if not items:
            self.fail(node, "path.start", "expected at least one start pose")
        out = []
        with self.branch() as part:
            for i, item in enumerate(items):
                key = "path.start" if node.kind == "map" else f"path.start[{i}]"
                with self.branch():
                    out.append(self.start_pose(item, key))
        self.settle(part)
        return tuple(out), node.kind != "map"

    def start_pose(self, item: Node, key: str) -> StartPose:
        """One ``{physical: [x, y, heading_deg], virtual: [...]}`` of ``path.start``."""
        with self.branch() as keys:
            m = self.mapping(item, key, ("physical", "virtual"))
        self.settle(keys)
        if not m:
            self.fail(item, key, "expected a physical or a virtual pose (or both)")
        poses = {}
        with self.branch() as part:
            for env, (_, pnode) in m.items():
                pkey = f"{key}.{env}"
                with self.branch():
                    if pnode.kind != "seq" or len(pnode.items) != 3:
                        self.fail(pnode, pkey, f"expected a pose [x, y, heading_deg] of three "
                                  f"numbers, got {describe(pnode)}")
                    x, y = self.point(Node(kind="seq", line=pnode.line, items=pnode.items[:2]),
                                      pkey)
                    h = self.param(_HEADING, pnode.items[2], f"{pkey}[2]")
                    poses[env] = Pose(x_m=x, y_m=y, heading_rad=math.radians(h))
        self.settle(part)
        return StartPose(**poses)

    def check_starts(self, pnode: Node, path: PathSpec, envs: dict, user: UserSpec) -> None:
        """Every fixed start keeps the body inside its environment's free space: inside the
        boundary, outside every obstacle, at least ``radius_m`` from every wall and obstacle."""
        snode = self.mapping(pnode, "path", None)["start"][1]
        if path.params.get("rng") == "c_rand":
            self.fail(snode, "path.start", "fixed start poses cannot be combined with rng "
                      "'c_rand' (the authors' stream draws the start poses); use rng: numpy")
        if path.model == "replay" and path.params["placement"] == "recorded" and any(
                s.virtual is not None for s in path.start):
            self.fail(snode, "path.start", "a replay with placement 'recorded' starts where the "
                      "recording does; give only a physical start, or use placement: start")
        items = [snode] if snode.kind == "map" else snode.items
        for i, (item, start) in enumerate(zip(items, path.start, strict=True)):
            key = "path.start" if snode.kind == "map" else f"path.start[{i}]"
            for env in ("physical", "virtual"):
                pose = getattr(start, env)
                if pose is None:
                    continue
                free = envs[env][1]
                p = shapely.Point(pose.x_m, pose.y_m)
                pnode = self.mapping(item, key, None)[env][1]
                if not free.contains(p):
                    self.fail(pnode, f"{key}.{env}", f"({pose.x_m:g}, {pose.y_m:g}) is not in "
                              f"the {env} free space (expected inside {env}.boundary and "
                              "outside every obstacle)")
                d = free.boundary.distance(p)
                if d < user.radius_m:
                    self.fail(pnode, f"{key}.{env}", f"({pose.x_m:g}, {pose.y_m:g}) is "
                              f"{d:.3g} m from a wall or obstacle; the body (radius "
                              f"{user.radius_m:g} m) must fit there")
    def controller(self, name: str, knode: Node, vnode: Node) -> ControllerSetting:
        """One entry of ``controllers:``: its parameters, each a scalar, and its ``reset``."""
        ck = f"controllers.{name}"
        if not name.strip():
            self.fail(knode, "controllers", "expected a controller name, got an empty key")
        if vnode.kind != "map":
            self.fail(vnode, ck, "expected a mapping of controller settings (use {} for "
                      f"none), got {describe(vnode)}")
        origin = {"": self.origin(knode, ck)}
        params: dict[str, Scalar] = {}
        reset = None
        with self.branch() as part:
            for p, (_, pnode) in vnode.keys.items():
                pk = f"{ck}.{p}"
                origin[p] = self.origin(pnode, pk)
                val = self.scalar(pnode, pk) if pnode.kind == "scalar" else None
                if p == "reset":
                    if not isinstance(val, str) or not val:
                        self.note(pnode, pk, "expected a reset-policy name (a string), got "
                                  f"{describe(pnode)}")
                    reset = val
                elif val is None:
                    self.note(pnode, pk, "expected a scalar (a number, true/false or a string), "
                              f"got {describe(pnode)}")
                elif isinstance(val, float) and not math.isfinite(val):
                    self.note(pnode, pk, f"expected a finite number, got {val!r}")
                else:
                    params[p] = val
        self.settle(part)
        return ControllerSetting(name=name, params=MappingProxyType(params), reset=reset,
                                 origin=MappingProxyType(origin))

    def controllers(self, node: Node):
        out: dict[str, ControllerSetting] = {}
        for name, (knode, vnode) in self.mapping(node, "controllers", None).items():
            with self.branch():
                out[name] = self.controller(name, knode, vnode)
        return MappingProxyType(out)


# --- environment files ---------------------------------------------------------------------------
def load_environment(source: str | os.PathLike):
    """Load and check an environment file as the physical environment of a world.

    Returns a :class:`walker.world.Environment`; raises :class:`~walker.errors.WorldError` (naming
    the environment file, the line and the key) for anything wrong with it. The virtual side of the
    check is a 10 × 10 m empty room, so the environment must fit the default user.
    """
    text, source_name, base_dir = environment_check(source)
    return loads_world(text, source=source_name, base_dir=base_dir).physical


# --- public API ----------------------------------------------------------------------------------
def loads_world(text: str | bytes, *, source: str | os.PathLike | None = None,
                base_dir: str | os.PathLike | None = None) -> World:
    """Build a :class:`~walker.world.World` from the text of a world file.

    Parameters
    ----------
    text : str or bytes
        The YAML (bytes must be UTF-8).
    source : path-like, optional
        Named in error messages and kept as ``World.source``; its stem is the default name.
    base_dir : path-like, optional
        Directory that relative file references (trajectory CSVs, the ``file`` path model) are
        resolved against. Without it, relative references are errors.

    Raises
    ------
    WorldError
        For anything wrong with the input (message ``FILE:LINE key.path: reason``).

    >>> loads_world("schema: 2", source="w.yaml")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    walker.errors.WorldError: w.yaml:1 schema: unsupported schema version 2; expected 1 ...
    """
    return _loads(text, source, base_dir)[0]


def _loads(text: str | bytes, source: str | os.PathLike | None,
           base_dir: str | os.PathLike | None) -> tuple[World, WorldReader]:
    src = None if source is None else str(source)
    if isinstance(text, bytes | bytearray):
        text = decode(bytes(text), src)
    elif not isinstance(text, str):
        raise TypeError(f"loads_world() expects str or bytes, got {type(text).__name__}")
    elif len(text) > MAX_FILE_BYTES:
        raise too_big(len(text), src, "characters")
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as e:
        raise WorldError("not valid text: a lone surrogate character", path=src,
                         line=text.count("\n", 0, e.start) + 1) from None
    src_path = None if source is None else Path(source)
    root = parse_tree(text, src)
    reader = WorldReader(src, None if base_dir is None else Path(os.path.abspath(base_dir)))
    name = src_path.stem if src_path and src_path.stem else "world"
    return reader.world(root, name, src_path), reader


def load_world(source: str | os.PathLike | Mapping, *,
               base_dir: str | os.PathLike | None = None) -> World:
    """Load and validate a world: a world file (YAML, schema 1) or the same content as a mapping.

    See ``docs/world-format.md``. Relative file references inside a file are resolved against the
    file's directory; inside a mapping, against ``base_dir`` (without it they are errors). A
    mapping is checked exactly like a file (its errors name the key path, without a line).

    >>> w = load_world({"schema": 1, "physical": {"boundary": [[0, 0], [4, 0], [4, 4], [0, 4]]},
    ...                 "virtual": {"boundary": [[0, 0], [9, 0], [9, 9], [0, 9]]}})
    >>> w.physical.center
    (2.0, 2.0)

    Raises
    ------
    WorldError
        If the file is missing, unreadable, too large, or malformed in any way.
    """
    if isinstance(source, Mapping):
        root = tree_from_object(source, None)
        reader = WorldReader(None, None if base_dir is None else Path(os.path.abspath(base_dir)))
        return reader.world(root, str(source.get("name", "world")) or "world", None)
    return _read_world_file(source)[0]


def world_files(path: str | os.PathLike) -> list[Path]:
    """The world file at ``path`` and every file it names (CSVs, included files), in reading
    order, after loading and validating the world: what a remote worker needs
    (:mod:`walker.files.bundle`)."""
    reader = world_reader(path)
    return [Path(os.path.abspath(path)), *dict.fromkeys(reader.files_read)]


def world_reader(path: str | os.PathLike) -> WorldReader:
    """The reader after loading the world file at ``path``: the files it read
    (``files_read``, ``includes``)."""
    return _read_world_file(path)[1]


def _read_world_file(source: str | os.PathLike) -> tuple[World, WorldReader]:
    p = Path(source)
    src = str(source)
    try:
        found = read_named(Path(os.path.abspath(p)), MAX_FILE_BYTES)
    except (OSError, ValueError) as e:  # ValueError: an embedded NUL in the name
        reason = getattr(e, "strerror", None) or str(e)
        raise WorldError(f"cannot read the world file: {reason}", path=src) from None
    if found.kind != "file":
        what = "is a directory" if found.kind == "dir" else "is not a regular file"
        raise WorldError(f"{what}; expected a world file (.yaml)", path=src)
    if found.size > MAX_FILE_BYTES:
        raise too_big(found.size, src)
    return _loads(decode(found.data, src), src, p.parent)


def bundled_worlds() -> dict[str, Path]:
    """The world files that ship with walker (package data of ``walker.worlds``), by name:
    ``exp1`` …, and OpenRDW's rooms as ``rooms/openrdw-L-1`` … (docs/model.md#openrdw-rooms)."""
    from importlib.resources import files

    folder = files("walker.worlds")
    out = {}
    for prefix, sub in (("", folder), ("rooms/", folder / "rooms")):
        if sub.is_dir():
            out |= {prefix + p.name.removesuffix(".yaml"): Path(str(p)) for p in sorted(
                sub.iterdir(), key=lambda q: q.name) if p.name.endswith(".yaml")}
    return out


def bundled_world(name: str) -> Path:
    """The path of the bundled world ``name`` (e.g. ``"exp1"``); ConfigError if there is none."""
    from walker.errors import ConfigError

    worlds = bundled_worlds()
    if name not in worlds:
        raise ConfigError(f"no bundled world {name!r}{suggest(name, worlds)}")
    return worlds[name]
