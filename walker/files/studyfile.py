"""Study files: one YAML file that names a whole experiment (``walker experiment STUDY.yaml``).

Format (schema 1; paths relative to the study file)::

    schema: 1
    name: ablation                 # optional, for the report title
    worlds: [../worlds/exp1.yaml, ../worlds/exp2.yaml]
    controllers:                   # names, or mappings with params / reset / reset_params
      - vispoly
      - {name: vispoly, params: {bisector: angular}}
      - {name: arc, reset: r2fd, reset_params: {normal: line}}
    paths: 100                     # paths 0..paths-1 per world, shared by every controller
    seed: 0
    users: [1, 2, 4]               # optional: users per trial, a sweep (default: each world's)
    sweep:                         # optional: a grid, every combination is run
      room_size_m: [5, 10, 20]     # the physical room scaled to this size (its longer side)
      path_model: [waypoints]      # path models (with their default parameters)
      reset: [two_one, r2fd]       # reset policies, for every controller
    hull_check: false              # optional: force the whole-body rules (as --hull-check)
    authors_antiparallel: false    # optional: the authors' zero-gain reset (docs/differences.md#antiparallel)
    rng: c_rand                    # optional: force path.rng of waypoint worlds (as --rng)
    arithmetic: authors            # optional: force simulation.arithmetic (as --arithmetic)

Errors are :class:`~walker.errors.WorldError` naming the file, line and key, like world files
(the same strict YAML reader, :mod:`walker.files.yamlfile`: no duplicate keys, no anchors, typed scalars).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from walker.defaults import ARITHMETIC_MODES, MAX_PATHS, MAX_USERS, PATH_RNGS
from walker.errors import WorldError, suggest
from walker.files.yamlfile import MAX_FILE_BYTES, Node, Reader, decode, parse_tree
from walker.params import Param
from walker.simulation.experiment import ControllerSpec, Study
from walker.simulation.sim import SimOptions

__all__ = ["StudyFile", "load_study", "loads_study", "is_study_file"]

SCHEMA_VERSION = 1
_TOP_KEYS = ("schema", "name", "worlds", "controllers", "paths", "seed", "users", "sweep",
             "hull_check", "authors_antiparallel", "rng", "arithmetic")
_SWEEP_KEYS = ("room_size_m", "path_model", "reset")
_SIZE = Param(name="room_size_m", default=10.0, kind=float, low=0.0, low_open=True, high=1e4,
              unit="m", cite="docs/model.md#sweeps", doc="the physical room's longer side")
_CONTROLLER_KEYS = ("name", "params", "reset", "reset_params")
_PATHS = Param(name="paths", default=100, kind=int, low=1, high=MAX_PATHS,
               cite="paper §Experiment Design (100 paths)",
               doc="paths per world")
_SEED = Param(name="seed", default=0, kind=int, low=0, cite="docs/model.md#random-streams", doc="run seed")
_FLAG = Param(name="authors_antiparallel", default=False, kind=bool, cite="docs/differences.md#antiparallel",
              doc="keep the authors' zero-gain reset for a target exactly behind the user")
_USERS = Param(name="users", default=1, kind=int, low=1, high=MAX_USERS,
                cite="docs/model.md#users", doc="users sharing the physical room")
_HULL = Param(name="hull_check", default=False, kind=bool, cite="docs/model.md#authors",
              doc="force the whole-body rules also in worlds that choose the authors'")
_RNG = Param(name="rng", default="numpy", kind=str, choices=PATH_RNGS, cite="docs/model.md#c-rand",
             doc="force the random stream of the waypoint worlds' paths")
_ARITHMETIC = Param(name="arithmetic", default="float64", kind=str, choices=ARITHMETIC_MODES,
                    cite="docs/model.md#arithmetic", doc="force simulation.arithmetic")


@dataclass(frozen=True, slots=True, kw_only=True)
class StudyFile:
    """A parsed study file: its name and the :class:`~walker.simulation.experiment.Study` it describes."""

    name: str
    study: Study
    source: str


def _controller(r: Reader, node: Node, key: str) -> ControllerSpec:
    from walker.controllers import CONTROLLERS, make_controller
    from walker.errors import ConfigError
    from walker.registry import ImportPathNotChecked
    from walker.resets import RESET_POLICIES, make_reset_policy

    reset_params: dict = {}
    rnodes: dict = {}
    if node.kind == "scalar":
        name, params, reset, pnodes = r.string(node, key, "a controller name"), {}, None, {}
        name_node = node
    else:
        m = r.mapping(node, key, _CONTROLLER_KEYS, required=("name",))
        name_node = m["name"][1]
        name = r.string(name_node, f"{key}.name", "a controller name")
        pnodes = {}
        if "params" in m:
            pm = r.mapping(m["params"][1], f"{key}.params", None)
            for k, (_, v) in pm.items():
                if v.kind != "scalar":
                    r.fail(v, f"{key}.params.{k}", "expected a number, string or boolean")
                pnodes[k] = v
        params = {k: r.scalar(v, f"{key}.params.{k}") for k, v in pnodes.items()}
        reset = None
        if "reset" in m:
            reset = r.string(m["reset"][1], f"{key}.reset", "a reset policy name")
            if reset not in RESET_POLICIES:
                r.fail(m["reset"][1], f"{key}.reset",
                       f"unknown reset policy {reset!r}{suggest(reset, RESET_POLICIES)}")
        if "reset_params" in m:
            rm = r.mapping(m["reset_params"][1], f"{key}.reset_params", None)
            rnodes = {}
            for k, (_, v) in rm.items():
                if v.kind != "scalar":
                    r.fail(v, f"{key}.reset_params.{k}", "expected a number, string or boolean")
                rnodes[k] = v
            reset_params = {k: r.scalar(v, f"{key}.reset_params.{k}") for k, v in rnodes.items()}
    if name not in CONTROLLERS:
        r.fail(name_node, key, f"unknown controller {name!r}{suggest(name, CONTROLLERS)}")
    try:
        ctrl = make_controller(name, **params)
    except ImportPathNotChecked:  # walker validate: a module:Class is not imported
        ctrl = None
    except ConfigError as e:
        bad = next((k for k in pnodes if repr(k) in str(e)), None)
        r.fail(pnodes.get(bad, node), f"{key}.params.{bad}" if bad else key, str(e))
    try:
        if reset or ctrl is not None:
            make_reset_policy(reset or ctrl.default_reset, **reset_params)
    except ImportPathNotChecked:
        pass
    except ConfigError as e:
        bad = next((k for k in rnodes if repr(k) in str(e)), None)
        r.fail(rnodes.get(bad, node), f"{key}.reset_params.{bad}" if bad else key, str(e))
    return ControllerSpec(name=name, params=tuple(params.items()), reset=reset,
                          reset_params=tuple(reset_params.items()))


def _sweep(r: Reader, node: Node, specs: list[ControllerSpec]):
    """The ``sweep:`` grid: world variants, and reset policies crossed with the controllers."""
    import dataclasses

    from walker.defaults import PATH_MODEL_PARAMS
    from walker.resets import RESET_POLICIES

    m = r.mapping(node, "sweep", _SWEEP_KEYS)
    if not m:
        r.fail(node, "sweep", f"expected at least one of {', '.join(_SWEEP_KEYS)}")
    sweep = []
    for key, (_, vnode) in m.items():
        items = r.seq(vnode, f"sweep.{key}", "values")
        if not items:
            r.fail(vnode, f"sweep.{key}", "expected at least one value")
        values = []
        for i, item in enumerate(items):
            k = f"sweep.{key}[{i}]"
            if key == "room_size_m":
                values.append(float(r.param(_SIZE, item, k)))
                continue
            name = r.string(item, k, "a name")
            table = PATH_MODEL_PARAMS if key == "path_model" else RESET_POLICIES
            if name not in table:
                what = "path model" if key == "path_model" else "reset policy"
                r.fail(item, k, f"unknown {what} {name!r}{suggest(name, table)}")
            values.append(name)
        if len(set(values)) < len(values):
            r.fail(vnode, f"sweep.{key}", "a value is listed twice")
        if key == "reset":
            specs = [dataclasses.replace(c, reset=v) for c in specs for v in values]
        else:
            sweep.append((key, tuple(values)))
    return specs, sweep


def loads_study(text: str | bytes, *, source: str | os.PathLike | None = None,
                base_dir: str | os.PathLike | None = None) -> StudyFile:
    """Parse the text of a study file; world paths are resolved against ``base_dir``."""
    src = None if source is None else str(source)
    if isinstance(text, bytes | bytearray):
        text = decode(bytes(text), src)
    root = parse_tree(text, src)
    base = Path(base_dir) if base_dir is not None else Path.cwd()
    r = Reader(src, base)
    if root is None:
        r.fail(None, None, "the file is empty; expected a mapping with 'schema: 1', 'worlds' "
               "and 'controllers'")
    top = r.top_mapping(root, _TOP_KEYS, "a study file", "schema, worlds, controllers",
                        required=("schema", "worlds", "controllers"))
    snode = top["schema"][1]
    v = r.scalar(snode, "schema") if snode.kind == "scalar" else None
    if v != SCHEMA_VERSION or isinstance(v, bool):
        r.fail(snode, "schema", f"unsupported schema {v!r}; expected {SCHEMA_VERSION}")
    name = r.string(top["name"][1], "name") if "name" in top else (
        Path(src).stem if src else "study")
    worlds = []
    wnodes = r.seq(top["worlds"][1], "worlds", "world file paths")
    if not wnodes:
        r.fail(top["worlds"][1], "worlds", "expected at least one world file")
    for i, w in enumerate(wnodes):
        rel = r.string(w, f"worlds[{i}]", "a world file path")
        p = Path(rel) if Path(rel).is_absolute() else base / rel
        if not p.is_file():
            r.fail(w, f"worlds[{i}]", f"no such world file: {str(p)!r}")
        worlds.append(str(p))
    if len(set(worlds)) != len(worlds):
        r.fail(top["worlds"][1], "worlds", "a world file is listed twice")
    cnodes = r.seq(top["controllers"][1], "controllers", "controllers")
    if not cnodes:
        r.fail(top["controllers"][1], "controllers", "expected at least one controller")
    specs = [_controller(r, c, f"controllers[{i}]") for i, c in enumerate(cnodes)]
    labels = [s.label for s in specs]
    if len(set(labels)) != len(labels):
        r.fail(top["controllers"][1], "controllers", "a controller (with the same parameters) is "
               "listed twice")
    paths = r.param(_PATHS, top["paths"][1], "paths") if "paths" in top else _PATHS.default
    seed = r.param(_SEED, top["seed"][1], "seed") if "seed" in top else _SEED.default
    flag = (r.param(_FLAG, top["authors_antiparallel"][1], "authors_antiparallel")
            if "authors_antiparallel" in top else _FLAG.default)
    hull = r.param(_HULL, top["hull_check"][1], "hull_check") if "hull_check" in top else False
    users: list[int] = []
    if "users" in top:
        unode = top["users"][1]
        items = [unode] if unode.kind == "scalar" else r.seq(unode, "users", "numbers of users")
        for i, item in enumerate(items):
            users.append(int(r.param(_USERS, item, f"users[{i}]" if unode.kind == "seq"
                                     else "users")))
        if not users or len(set(users)) < len(users):
            r.fail(unode, "users", f"expected distinct numbers of users, got {users}")
    rng = r.param(_RNG, top["rng"][1], "rng") if "rng" in top else None
    arith = r.param(_ARITHMETIC, top["arithmetic"][1], "arithmetic") if "arithmetic" in top else None
    sweep: list[tuple[str, tuple]] = []
    if "sweep" in top:
        specs, sweep = _sweep(r, top["sweep"][1], specs)
    study = Study(worlds=tuple(worlds), controllers=tuple(specs), paths=int(paths),
                  seed=int(seed), options=SimOptions(antiparallel_fix=not flag, hull_check=hull,
                                                     rng=rng, arithmetic=arith),
                  users=tuple(users), sweep=tuple(sweep))
    return StudyFile(name=name, study=study, source=src or "<study>")


def load_study(path: str | os.PathLike) -> StudyFile:
    """Load and validate a study file (see the module notes)."""
    p = Path(path)
    try:
        if p.stat().st_size > MAX_FILE_BYTES:
            raise WorldError(f"the file is larger than {MAX_FILE_BYTES} bytes", path=str(p))
        data = p.read_bytes()
    except OSError as e:
        raise WorldError(f"cannot read the study file: {e.strerror or e}", path=str(p)) from None
    return loads_study(data, source=str(p), base_dir=p.parent)


def is_study_file(path: str | os.PathLike) -> bool:
    """Does the file look like a study file (a top-level ``worlds:`` key) rather than a world?"""
    import stat

    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_FILE_BYTES:
            return False
        root = parse_tree(decode(Path(path).read_bytes(), str(path)), str(path))
    except (OSError, ValueError, WorldError):  # ValueError: a NUL in the name
        return False
    return root is not None and root.kind == "map" and "worlds" in root.keys
