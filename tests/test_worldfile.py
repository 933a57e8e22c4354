"""World-file loader: bundled worlds, every malformed-input rule, and fuzzing (walker.files.worldfile)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from walker.defaults import MOVING_OBSTACLE_SIDES, ORCA_PARAMS, WAYPOINT_PARAMS
from walker.errors import WorldError
from walker.files.worldfile import MAX_DEPTH, MAX_FILE_BYTES, load_world, loads_world, read_xy_csv
from walker.types import SimulationRules

WORLDS = Path(__file__).resolve().parents[1] / "worlds"

# A minimal valid world (lines 1-5); cases append lines from line 6 on.
OK = (
    "schema: 1\n"
    "physical:\n"
    "  boundary: [[0, 0], [10, 0], [10, 10], [0, 10]]\n"
    "virtual:\n"
    "  boundary: [[0, 0], [20, 0], [20, 20], [0, 20]]\n"
)
# The same split after the physical boundary (lines 1-3): physical keys go on line 4 on.
PHYS = "schema: 1\nphysical:\n  boundary: [[0, 0], [10, 0], [10, 10], [0, 10]]\n"
VIRT = "virtual:\n  boundary: [[0, 0], [20, 0], [20, 20], [0, 20]]\n"
SQUARE = "[[1, 1], [2, 1], [2, 2], [1, 2]]"


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _load(tmp_path: Path, text: str | bytes, files: dict[str, str] | None = None):
    for name, content in (files or {}).items():
        (tmp_path / name).write_text(content)
    p = tmp_path / "bad.yaml"
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text)
    return load_world(p)


# --- bundled worlds ------------------------------------------------------------------------------
BUNDLED = {
    # file: (physical vertices per ring, virtual vertices per ring, physical moving, virtual moving)
    "exp1.yaml": ([4, 4, 4, 4, 4], [4, 4, 4, 4, 4, 4, 4], 0, 0),
    "exp2.yaml": ([4, 4, 4, 4], [4, 3, 5, 4, 6, 4, 4, 4, 4, 4, 4], 0, 0),
    "exp3.yaml": ([4, 4, 4, 4, 4], [4, 3, 5, 4, 6, 4, 4, 4, 4, 4, 4], 0, 0),
    "exp4.yaml": ([4, 4, 4, 4], [4], 0, 4),
    "exp4-17x12.yaml": ([4, 4, 4, 4], [4], 0, 4),
    "pedestrian.yaml": ([4], [4, 4, 4, 4, 4], 1, 0),
    "empty-square.yaml": ([4], [4], 0, 0),
    "cart.yaml": ([4], [4, 4, 4, 4], 1, 0),
    "bus.yaml": ([4], [4], 0, 2),
}


def test_every_bundled_world_is_listed():
    assert sorted(p.name for p in WORLDS.glob("*.yaml")) == sorted(BUNDLED)


@pytest.mark.parametrize("name", sorted(BUNDLED))
def test_bundled_world_loads(name):
    phys_rings, virt_rings, n_pm, n_vm = BUNDLED[name]
    w = load_world(WORLDS / name)
    assert w.name == name.removesuffix(".yaml") and w.label == w.name
    assert w.description
    for env, rings, n_moving in ((w.physical, phys_rings, n_pm), (w.virtual, virt_rings, n_vm)):
        got = [len(env.boundary)] + [len(o) for o in env.obstacles]
        assert got == rings
        for ring in (env.boundary, *env.obstacles):
            assert ring.dtype == np.float64 and not ring.flags.writeable
            assert _signed_area(ring) > 0  # counter-clockwise
        assert len(env.moving_obstacles) == n_moving
        assert len(env.spec.obstacle_names) == len(env.obstacles)


def test_exp1_coordinates_match_the_paper_table():
    w = load_world(WORLDS / "exp1.yaml")
    assert w.physical.boundary.tolist() == [[-6, -6], [6, -6], [6, 6], [-6, 6]]
    assert w.virtual.boundary.tolist() == [[-11, -6], [6, -6], [6, 6], [-11, 6]]
    assert w.virtual.obstacles[5].tolist() == [[-9, -4], [-6, -4], [-6, -1], [-9, -1]]
    assert w.physical.spec.obstacle_names == ("obstacle 1", "obstacle 2", "obstacle 3",
                                              "obstacle 4")
    assert w.path.model == "waypoints" and dict(w.path.params) == {
        n: p.default for n, p in WAYPOINT_PARAMS.items()}


def test_exp2_clockwise_rings_are_reversed_keeping_the_first_vertex():
    w = load_world(WORLDS / "exp2.yaml")
    # table: (0, 2), (2, 1), (1, -2), (-1, -2), (-2, 1) (clockwise)
    assert w.virtual.obstacles[1].tolist() == [[0, 2], [-2, 1], [-1, -2], [1, -2], [2, 1]]
    # table: (10, -10), (10, 10), (-10, 10), (-10, -10) is already counter-clockwise
    assert w.virtual.boundary.tolist() == [[10, -10], [10, 10], [-10, 10], [-10, -10]]
    # obstacle 3 of the physical room shares the wall y = 5 (allowed)
    assert w.physical.obstacles[2][:, 1].max() == 5


@pytest.mark.parametrize("name, width", [("exp4.yaml", 10), ("exp4-17x12.yaml", 17)])
def test_exp4_orca_obstacles(name, width):
    w = load_world(WORLDS / name)
    x0, _, x1, _ = w.virtual.bounds
    assert x1 - x0 == width
    # the authors' ORCA agents have no vertices (docs/differences.md#exp4-geometry): the paper worlds say so
    assert w.path.model == "orca" and dict(w.path.params) == {
        n: p.default for n, p in ORCA_PARAMS.items()} | {"obstacle_geometry": "none"}
    names = [m.name for m in w.virtual.moving_obstacles]
    assert names == ["moving obstacle 1", "moving obstacle 2", "moving obstacle 3",
                     "moving obstacle 4"]
    for m in w.virtual.moving_obstacles:
        assert (m.radius_m, m.sides, m.motion, m.trajectory, m.loop) == (0.5, 8, "orca", None,
                                                                          False)


def test_pedestrian_walks_back_and_forth():
    w = load_world(WORLDS / "pedestrian.yaml")
    (m,) = w.physical.moving_obstacles
    t = m.trajectory
    assert m.name == "pedestrian" and m.motion == "trajectory" and m.loop and m.radius_m == 0.3
    assert t.dtype == np.float64 and not t.flags.writeable and t.shape[1] == 2
    step = np.hypot(*np.diff(np.vstack([t, t[:1]]), axis=0).T)  # loop closes back to the start
    assert np.allclose(step, 0.6 * w.user.timestep_s)
    assert t[0].tolist() == [-3, 0] and t[:, 0].max() == pytest.approx(3)
    assert w.virtual.spec.obstacle_names == ("crate", "table", "shelf", "pillar")


# --- values the loader accepts ---------------------------------------------------------------
def test_defaults_and_conversions():
    w = loads_world(OK)
    assert w.name == "world" and w.source is None and w.description == ""
    assert w.user.turn_speed_rad_per_s == pytest.approx(math.pi / 2)
    assert w.user.trigger_distance_m == pytest.approx(0.7)
    assert w.path.model == "waypoints" and w.controllers == {}
    w = loads_world(OK + "user: {turn_speed_deg_per_s: 180, radius_m: 0.25}\n", source="a/b.yml")
    assert w.name == "b" and w.source == Path("a/b.yml")
    assert w.user.turn_speed_rad_per_s == pytest.approx(math.pi)
    assert isinstance(w.user.radius_m, float)


def test_scientific_notation_is_a_number():
    w = loads_world(OK + "path: {waypoints: 1e3, min_distance_m: 2.5E-1, max_distance_m: 1.0e1}\n")
    assert w.path.params["waypoints"] == 1000 and isinstance(w.path.params["waypoints"], int)
    assert w.path.params["min_distance_m"] == 0.25 and w.path.params["max_distance_m"] == 10.0
    w = loads_world(OK + "user: {radius_m: !!float 1, walk_speed_mps: 1_0}\n")
    assert w.user.radius_m == 1.0 and w.user.walk_speed_mps == 10.0


def test_obstacle_names_and_forms():
    w = loads_world(PHYS + f"  obstacles:\n    - {SQUARE}\n    - name: desk\n"
                    "      vertices: [[5, 5], [5, 6], [6, 6], [6, 5]]\n" + VIRT)
    assert w.physical.spec.obstacle_names == ("obstacle 1", "desk")
    assert w.physical.obstacles[1].tolist() == [[5, 5], [6, 5], [6, 6], [5, 6]]


def test_obstacles_may_touch_the_boundary_and_each_other():
    loads_world(PHYS + "  obstacles:\n"
                "    - [[0, 0], [3, 0], [3, 3], [0, 3]]\n"        # in a corner, two shared edges
                "    - [[3, 0], [5, 0], [5, 3], [3, 3]]\n"        # shares an edge with the first
                "    - [[5, 3], [6, 3], [6, 4], [5, 4]]\n" + VIRT)  # touches at a vertex


def test_path_orca_without_moving_obstacles_and_params():
    w = loads_world(OK + "path: {model: orca, rounds: 10, conversion: recorded}\n")
    assert w.path.params["rounds"] == 10 and w.path.params["conversion"] == "recorded"
    assert w.path.params["neighbor_dist_m"] == ORCA_PARAMS["neighbor_dist_m"].default


def test_path_file_model(tmp_path):
    w = _load(tmp_path, OK + "path: {model: file, file: walk.csv}\n",
              {"walk.csv": "x,y\n1,1\n5, 5\n\n# comment\n10,3\n"})
    assert w.path.params["file"] == str(tmp_path / "walk.csv")


def test_moving_obstacles(tmp_path):
    text = (OK + "  moving_obstacles:\n"
            "    - {name: w, radius_m: 0.5, count: 3, motion: trajectory, trajectory: t.csv}\n"
            "    - {radius_m: 0.25, sides: 12, motion: waypoints, speed_mps: 1,\n"
            "       waypoints: [[2, 2], [2, 4.02], [4, 4.02]]}\n"
            "    - {radius_m: 0.5, motion: trajectory, trajectory: t.csv, loop: true}\n")
    w = _load(tmp_path, text, {"t.csv": "x,y\n5,5\n5.1,5\n"})
    ms = w.virtual.moving_obstacles
    assert [m.name for m in ms] == ["w-1", "w-2", "w-3", "moving obstacle 4", "moving obstacle 5"]
    assert ms[0].trajectory.tolist() == [[5, 5], [5.1, 5]] and ms[0].sides == MOVING_OBSTACLE_SIDES
    assert not ms[0].loop and ms[4].loop
    t = ms[3].trajectory
    assert ms[3].sides == 12 and t[0].tolist() == [2, 2] and t[-1].tolist() == [4, 4.02]
    steps = np.hypot(*np.diff(t, axis=0).T)
    assert np.all(steps <= 0.05 + 1e-12)
    assert len(t) == 82  # 4.02 m: 81 samples 0.05 m apart, then the end point
    for m in ms:
        assert m.motion == "trajectory" and not m.trajectory.flags.writeable


def test_read_xy_csv(tmp_path):
    (tmp_path / "ok.csv").write_text("\ufeffx,y\n# comment\n1, 2\n\n3,4.5\n")
    pts = read_xy_csv(tmp_path / "ok.csv")
    assert pts.tolist() == [[1, 2], [3, 4.5]] and not pts.flags.writeable
    (tmp_path / "bad.csv").write_text("x,y\n1,2\n3\n")
    with pytest.raises(WorldError, match=r"bad\.csv:3: expected 'x,y' \(two finite numbers"):
        read_xy_csv(tmp_path / "bad.csv")
    with pytest.raises(WorldError, match=r"nope\.csv: \(.*\) cannot be read: No such file"):
        read_xy_csv(tmp_path / "nope.csv")


def test_simulation_rules_reset_settings_and_centre(tmp_path):
    w = _load(tmp_path, OK)
    assert w.rules == SimulationRules() and w.rules.body and w.resets == {}
    assert w.physical.center == (5.0, 5.0)  # the middle of the empty square
    w = _load(tmp_path, PHYS + "  obstacles: [[[4, 4], [6, 4], [6, 6], [4, 6]]]\n" + VIRT
              + "simulation: {contact: centre, facing_normal: line, reset_escape: false,"
              " moving_pause: authors}\nresets:\n  mr2c: {center: origin, normal: origin_line}\n")
    assert w.rules == SimulationRules(contact="centre", facing_normal="line", reset_escape=False,
                                      moving_pause="authors")
    assert dict(w.resets["mr2c"].params) == {"center": "origin", "normal": "origin_line"}
    assert w.resets["mr2c"].origin["normal"].endswith(":9 resets.mr2c.normal")
    cx, cy = w.physical.center  # the largest free circle avoids the middle box
    assert not (4 <= cx <= 6 and 4 <= cy <= 6)
    w = _load(tmp_path, PHYS + "  center: [2.5, 7]\n" + VIRT)
    assert w.physical.center == (2.5, 7.0) and w.physical.named_center("origin") == (0.0, 0.0)
    assert w.physical.named_center("bbox") == (5.0, 5.0)


def test_the_paper_worlds_choose_the_authors_rules():
    for name in ("exp1", "exp2", "exp3", "exp4", "exp4-17x12"):
        w = load_world(WORLDS / f"{name}.yaml")
        assert w.rules == SimulationRules(contact="centre", facing_normal="line",
                                          reset_escape=False, moving_pause="authors"), name
        assert dict(w.controllers["s2c"].params) == {"center": "origin"}
        assert dict(w.resets["mr2c"].params) == {"center": "origin", "normal": "origin_line"}
    for name in ("empty-square", "pedestrian"):
        assert load_world(WORLDS / f"{name}.yaml").rules == SimulationRules()


def test_controller_settings_and_origins(tmp_path):
    w = _load(tmp_path, OK + "controllers:\n"
              "  vispoly:\n"
              "    reset: r2fd\n"
              "    bisector: angular\n"
              "    gain: 1.5\n"
              "    slices: 8\n"
              "    debug: true\n"
              "    mode: yes\n"
              "  arc: {}\n")
    vp = w.controllers["vispoly"]
    assert vp.name == "vispoly" and vp.reset == "r2fd"
    assert dict(vp.params) == {"bisector": "angular", "gain": 1.5, "slices": 8, "debug": True,
                               "mode": "yes"}
    src = str(tmp_path / "bad.yaml")
    assert vp.origin[""] == f"{src}:7 controllers.vispoly"
    assert vp.origin["reset"] == f"{src}:8 controllers.vispoly.reset"
    assert vp.origin["gain"] == f"{src}:10 controllers.vispoly.gain"
    assert w.controllers["arc"].params == {} and w.controllers["arc"].reset is None


# --- malformed input: one case per rule ----------------------------------------------------------
MO = OK + "  moving_obstacles:\n    - "  # a virtual moving obstacle on line 7
MOP = PHYS + "  moving_obstacles:\n    - "  # a physical moving obstacle on line 5
ORCA = "\npath: {model: orca}\n"
# billion laughs: nine levels of nine aliases each
BOMB = "schema: 1\na: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"{c}: &{c} [{', '.join(['*' + p] * 9)}]\n"
    for p, c in zip("abcdefgh", "bcdefghi", strict=True))

CASES = [
    # (id, world text, extra files, pattern)
    # -- the file as a whole
    ("empty", "", None, r"bad\.yaml: the file is empty"),
    ("only-comments", "# nothing here\n\n", None, r"bad\.yaml: the file is empty"),
    ("top-list", "- 1\n- 2\n", None, r"bad\.yaml:1: expected a mapping at the top level.*got a "
     r"list of 2 items"),
    ("top-scalar", "hello\n", None, r"bad\.yaml:1: expected a mapping at the top level.*got "
     r"a string of 5 characters: not a world file"),
    ("syntax", "schema: 1\nphysical:\n  boundary: [[0, 0], [1, 0]\nvirtual: {}\n", None,
     r"bad\.yaml:4: not valid YAML"),
    ("tab-indent", "schema: 1\nphysical:\n\tboundary: []\n", None,
     r"bad\.yaml:3: a tab in the indentation \(YAML allows only spaces\)$"),
    ("non-utf8", b"schema: 1\nname: caf\xe9\n", None, r"bad\.yaml:2: not UTF-8 text: byte 0xe9"),
    ("binary", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", None, r"bad\.yaml:1: not UTF-8 text"),
    ("nul", "schema: 1\nname: a\x00b\n", None, r"bad\.yaml:2: not valid YAML: unacceptable "
     r"character #x0000"),
    ("deep", "schema: 1\nx: " + "[" * 200 + "]" * 200 + "\n", None,
     rf"bad\.yaml:2: lists and mappings are nested more than {MAX_DEPTH} levels deep"),
    ("two-documents", OK + "---\n" + OK, None, r"bad\.yaml:6: expected a single YAML document"),
    ("anchor", OK + "user: &u {radius_m: 0.5}\n", None,
     r"bad\.yaml:6: anchors and aliases are not supported \(found anchor '&u'\)"),
    ("alias-bomb", BOMB, None, r"bad\.yaml:2: anchors and aliases are not supported"),
    ("tag-python", OK + "name: !!python/object/apply:os.system [ls]\n", None,
     r"bad\.yaml:6: YAML tag '!!python/object/apply:os.system' is not supported"),
    ("tag-custom", OK + "name: !thing x\n", None, r"bad\.yaml:6: YAML tag '!thing' is not "
     r"supported"),
    ("tag-binary", OK + "name: !!binary aGVsbG8=\n", None, r"bad\.yaml:6: YAML tag '!!binary'"),
    ("tag-int-mismatch", OK + "user: {radius_m: !!int 0.5}\n", None,
     r"bad\.yaml:6 user\.radius_m: a !!int value must be a number, got '0\.5'"),
    ("complex-key", OK + "? [a, b]\n: 1\n", None,
     r"bad\.yaml:6: mapping keys must be names, not lists or mappings"),
    # -- keys
    ("duplicate-top", OK + "physical:\n  boundary: []\n", None,
     r"bad\.yaml:6 physical: duplicate key 'physical' \(first at line 2, again at line 6\)"),
    ("duplicate-nested", PHYS + "  boundary: [[0, 0], [1, 0], [1, 1]]\n" + VIRT, None,
     r"bad\.yaml:4 physical\.boundary: duplicate key 'boundary' \(first at line 3, again at "
     r"line 4\)"),
    ("duplicate-deep", OK + "  moving_obstacles:\n    - {radius_m: 1, radius_m: 2}\n", None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.radius_m: duplicate key 'radius_m'"),
    ("unknown-top", OK + "usr: {radius_m: 0.3}\n", None,
     r"bad\.yaml:6 usr: unknown key 'usr' \(did you mean 'user'\?\)"),
    ("unknown-env", PHYS + "  obstacels: []\n" + VIRT, None,
     r"bad\.yaml:4 physical\.obstacels: unknown key 'obstacels' \(did you mean 'obstacles'\?\)"),
    ("unknown-obstacle", PHYS + f"  obstacles:\n    - {{name: a, verts: {SQUARE}}}\n" + VIRT, None,
     r"bad\.yaml:5 physical\.obstacles\[0\]\.verts: unknown key 'verts' \(did you mean "
     r"'vertices'\?\)"),
    ("unknown-user", OK + "user:\n  radius: 0.3\n", None,
     r"bad\.yaml:7 user\.radius: unknown key 'radius' \(did you mean 'radius_m'\?\)"),
    ("unknown-path", OK + "path:\n  waypoint: 10\n", None,
     r"bad\.yaml:7 path\.waypoint: unknown key 'waypoint' for path model 'waypoints' \(did you "
     r"mean 'waypoints'\?\)"),
    ("path-key-of-other-model", OK + "path:\n  rounds: 10\n", None,
     r"bad\.yaml:7 path\.rounds: unknown key 'rounds' for path model 'waypoints' \('rounds' is "
     r"a parameter of path model 'orca'\)"),
    ("unknown-moving", MO + "{radius_m: 1, motion: orca, speed: 1}" + ORCA, None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.speed: unknown key 'speed' \(did you mean "
     r"'speed_mps'\?\)"),
    ("missing-schema", OK.replace("schema: 1\n", ""), None,
     r"bad\.yaml:1: missing required key 'schema'"),
    ("missing-physical", "schema: 1\n" + VIRT, None,
     r"bad\.yaml:1: missing required key 'physical'"),
    ("missing-virtual", PHYS, None, r"bad\.yaml:1: missing required key 'virtual'"),
    ("missing-boundary", "schema: 1\nphysical:\n  obstacles: []\n" + VIRT, None,
     r"bad\.yaml:3 physical: missing required key 'boundary'"),
    ("missing-vertices", PHYS + "  obstacles:\n    - {name: desk}\n" + VIRT, None,
     r"bad\.yaml:5 physical\.obstacles\[0\]: missing required key 'vertices'"),
    ("missing-radius", MO + "{motion: orca}" + ORCA, None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]: missing required key 'radius_m'"),
    ("missing-motion", MO + "{radius_m: 1}" + ORCA, None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]: missing required key 'motion'"),
    # -- schema
    ("schema-2", OK.replace("schema: 1", "schema: 2"), None,
     r"bad\.yaml:1 schema: unsupported schema version 2; expected 1"),
    ("schema-float", OK.replace("schema: 1", "schema: 1.0"), None,
     r"bad\.yaml:1 schema: expected the integer 1, got 1\.0"),
    ("schema-string", OK.replace("schema: 1", "schema: '1'"), None,
     r"bad\.yaml:1 schema: expected the integer 1, got '1'"),
    ("schema-bool", OK.replace("schema: 1", "schema: true"), None,
     r"bad\.yaml:1 schema: expected the integer 1, got True"),
    # -- scalar types
    ("yes-is-not-a-number", OK + "user:\n  radius_m: yes\n", None,
     r"bad\.yaml:7 user\.radius_m: expected a number in \(0, inf\), got 'yes'"),
    ("on-is-not-a-number", OK + "user:\n  walk_speed_mps: on\n", None,
     r"bad\.yaml:7 user\.walk_speed_mps: expected a number in \(0, inf\), got 'on'"),
    ("true-is-not-a-number", OK + "user:\n  radius_m: true\n", None,
     r"bad\.yaml:7 user\.radius_m: expected a number in \(0, inf\), got True"),
    ("quoted-number", OK + "user:\n  radius_m: '0.5'\n", None,
     r"bad\.yaml:7 user\.radius_m: radius_m is the string '0\.5' \(quoted\); write 0\.5 without "
     r"quotes$"),
    ("word-for-number", OK + "user:\n  radius_m: big\n", None,
     r"bad\.yaml:7 user\.radius_m: expected a number in \(0, inf\), got 'big'"),
    ("null-for-number", OK + "user:\n  radius_m:\n", None,
     r"bad\.yaml:7 user\.radius_m: expected a number in \(0, inf\), got null"),
    ("list-for-number", OK + "user:\n  radius_m: [1]\n", None,
     r"bad\.yaml:7 user\.radius_m: expected a number in \(0, inf\), got a list of 1 item"),
    ("yaml-nan", OK + "user:\n  radius_m: .nan\n", None,
     r"bad\.yaml:7 user\.radius_m: expected a finite number, got nan"),
    ("python-nan", OK + "user:\n  radius_m: nan\n", None,
     r"bad\.yaml:7 user\.radius_m: expected a finite number, got nan"),
    ("inf", OK + "user:\n  walk_speed_mps: .inf\n", None,
     r"bad\.yaml:7 user\.walk_speed_mps: expected a finite number, got inf"),
    ("neg-inf-coordinate", "schema: 1\nphysical:\n  boundary: [[0, 0], [-.inf, 0], [1, 1]]\n"
     + VIRT, None, r"bad\.yaml:3 physical\.boundary\[1\]\[0\]: expected a finite number, got -inf"),
    ("exponent-parses", OK + "path: {min_distance_m: -2.5E-1}\n", None,
     r"bad\.yaml:6 path\.min_distance_m: expected a number in \(0, inf\), got -0\.25"),
    ("yes-for-bool", MO + "{radius_m: 1, motion: trajectory, trajectory: t.csv, loop: yes}",
     {"t.csv": "5,5\n"}, r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.loop: expected true or "
     r"false, got 'yes'"),
    ("name-list", OK + "name: [a]\n", None, r"bad\.yaml:6 name: expected a string, got a list"),
    ("name-empty", OK + "name: ''\n", None, r"bad\.yaml:6 name: expected a string, got ''"),
    # -- vertices and rings
    ("boundary-not-list", "schema: 1\nphysical:\n  boundary: square\n" + VIRT, None,
     r"bad\.yaml:3 physical\.boundary: expected a list of \[x, y\] vertices, got 'square'"),
    ("vertex-triple", "schema: 1\nphysical:\n  boundary: [[0, 0], [10, 0, 1], [10, 10]]\n" + VIRT,
     None, r"bad\.yaml:3 physical\.boundary\[1\]: expected a vertex \[x, y\] of two numbers, got "
     r"a list of 3 items"),
    ("vertex-scalar", "schema: 1\nphysical:\n  boundary:\n    - [0, 0]\n    - 10\n    - [5, 5]\n"
     + VIRT, None, r"bad\.yaml:5 physical\.boundary\[1\]: expected a vertex \[x, y\] of two "
     r"numbers, got 10"),
    ("vertex-mapping", "schema: 1\nphysical:\n  boundary: [[0, 0], {x: 1, y: 0}, [1, 1]]\n"
     + VIRT, None, r"bad\.yaml:3 physical\.boundary\[1\]: expected a vertex \[x, y\].*got a "
     r"mapping"),
    ("vertex-string", "schema: 1\nphysical:\n  boundary: [[0, 0], [10, x], [10, 10]]\n" + VIRT,
     None, r"bad\.yaml:3 physical\.boundary\[1\]\[1\]: expected a number in \[-1e\+06, 1e\+06\], "
     r"got 'x'"),
    ("vertex-far", "schema: 1\nphysical:\n  boundary: [[0, 0], [1e9, 0], [10, 10]]\n" + VIRT,
     None, r"bad\.yaml:3 physical\.boundary\[1\]\[0\]: expected a number in \[-1e\+06, 1e\+06\], "
     r"got 1000000000\.0"),
    ("two-vertices", "schema: 1\nphysical:\n  boundary: [[0, 0], [10, 0]]\n" + VIRT, None,
     r"bad\.yaml:3 physical\.boundary: expected a ring of at least 3 vertices, got 2"),
    ("repeated-vertex", "schema: 1\nphysical:\n  boundary:\n    - [0, 0]\n    - [10, 0]\n"
     "    - [10, 0]\n    - [10, 10]\n" + VIRT, None, r"bad\.yaml:6 physical\.boundary\[2\]: "
     r"vertex 2 \(10, 0\) repeats vertex 1; expected distinct consecutive vertices"),
    ("closed-ring", "schema: 1\nphysical:\n  boundary: [[0, 0], [10, 0], [10, 10], [0, 0]]\n"
     + VIRT, None, r"bad\.yaml:3 physical\.boundary\[3\]: vertex 3 repeats vertex 0 \(0, 0\); "
     r"rings close by themselves"),
    ("collinear", "schema: 1\nphysical:\n  boundary: [[0, 0], [5, 0], [10, 0], [7, 0]]\n" + VIRT,
     None, r"bad\.yaml:3 physical\.boundary: ring encloses no area \(its 4 vertices are "
     r"collinear\)"),
    ("self-intersecting", "schema: 1\nphysical:\n  boundary: [[0, 0], [10, 10], [10, 0], "
     "[0, 10]]\n" + VIRT, None, r"bad\.yaml:3 physical\.boundary: polygon is invalid "
     r"\(self-intersection at \(5, 5\)\); expected a simple ring"),
    ("self-touching", PHYS + "  obstacles:\n    - [[1, 1], [5, 1], [5, 5], [3, 1], [1, 5]]\n"
     + VIRT, None, r"bad\.yaml:5 physical\.obstacles\[0\]: polygon is invalid \(ring "
     r"self-intersection at \(3, 1\)\)"),
    ("obstacle-vertex-bad", PHYS + "  obstacles:\n    - [[1, 1], [2, 1]]\n    - name: desk\n"
     "      vertices: [[1, 1], [2, 1]]\n" + VIRT, None,
     r"bad\.yaml:5 physical\.obstacles\[0\]: expected a ring of at least 3 vertices, got 2"),
    ("obstacle-mapping-vertex-bad", PHYS + f"  obstacles:\n    - {SQUARE}\n    - name: desk\n"
     "      vertices: [[5, 5], [6, 5], [6]]\n" + VIRT, None,
     r"bad\.yaml:7 physical\.obstacles\[1\]\.vertices\[2\]: expected a vertex \[x, y\]"),
    ("obstacle-scalar", PHYS + "  obstacles: [5]\n" + VIRT, None,
     r"bad\.yaml:4 physical\.obstacles\[0\]: expected an obstacle \(a list of \[x, y\] vertices "
     r"or a mapping \{name, vertices\} or \{name, circle\}\), got 5"),
    ("obstacles-null", PHYS + "  obstacles:\n" + VIRT, None,
     r"bad\.yaml:4 physical\.obstacles: expected a list of obstacles.*got null"),
    # -- obstacles against the boundary and each other
    ("obstacle-outside", PHYS + "  obstacles:\n    - [[11, 1], [12, 1], [12, 2], [11, 2]]\n"
     + VIRT, None, r"bad\.yaml:5 physical\.obstacles\[0\]: obstacle lies outside "
     r"physical\.boundary \(around \(11\.5, 1\.5\)\); expected it inside the boundary"),
    ("obstacle-crossing", PHYS + f"  obstacles:\n    - {SQUARE}\n"
     "    - [[9, 1], [12, 1], [12, 2], [9, 2]]\n" + VIRT, None,
     r"bad\.yaml:6 physical\.obstacles\[1\]: obstacle crosses physical\.boundary \(2 m² of it "
     r"lies outside, around .*\(touching the boundary is allowed\)"),
    ("obstacles-overlap", PHYS + "  obstacles:\n    - [[1, 1], [3, 1], [3, 3], [1, 3]]\n"
     "    - {name: desk, vertices: [[2, 2], [4, 2], [4, 4], [2, 4]]}\n" + VIRT, None,
     r"bad\.yaml:6 physical\.obstacles\[1\]: obstacle overlaps physical\.obstacles\[0\] "
     r"\('obstacle 1'\) by 1 m² around \(2\.5, 2\.5\); merge overlapping obstacles into one "
     r"polygon"),
    ("obstacle-inside-obstacle", PHYS + "  obstacles:\n    - [[1, 1], [5, 1], [5, 5], [1, 5]]\n"
     f"    - {SQUARE.replace('1', '3')}\n" + VIRT, None,
     r"bad\.yaml:6 physical\.obstacles\[1\]: obstacle overlaps physical\.obstacles\[0\].*merge"),
    ("obstacle-duplicate-name", PHYS + f"  obstacles:\n    - {{name: a, vertices: {SQUARE}}}\n"
     "    - {name: a, vertices: [[5, 5], [6, 5], [6, 6]]}\n" + VIRT, None,
     r"bad\.yaml:6 physical\.obstacles\[1\]: duplicate obstacle name 'a' \(also "
     r"physical\.obstacles\[0\]\)"),
    # -- the user must fit
    ("user-does-not-fit", "schema: 1\nphysical:\n  boundary: [[0, 0], [1.3, 0], [1.3, 9], [0, 9]]\n"
     + VIRT, None, r"bad\.yaml:2 physical: no position is at least 0\.70 m from every wall and "
     r"obstacle; the user \(radius 0\.5 m \+ reset buffer 0\.2 m\) does not fit$"),
    ("user-does-not-fit-obstacles", OK + "  obstacles:\n"
     "    - [[0.8, 0.8], [19.2, 0.8], [19.2, 19.2], [0.8, 19.2]]"
     "\nuser: {radius_m: 0.4, reset_buffer_m: 0.1}\n", None, r"bad\.yaml:4 virtual: no position "
     r"is at least 0\.50 m from every wall and obstacle; the user \(radius 0\.4 m \+ reset buffer "
     r"0\.1 m\) does not fit"),
    ("user-fits-almost-nowhere", "schema: 1\nphysical:\n  boundary: [[0, 0], [100, 0], [100, 100],"
     " [0, 100]]\n  obstacles:\n    - [[1.5, 0], [100, 0], [100, 100], [0, 100], [0, 1.5], "
     "[1.5, 1.5]]\n" + VIRT, None, r"bad\.yaml:2 physical: the user fits in only 0\.01 m² of the "
     r"1e\+04 m² bounding box"),
    # -- user parameters (ranges from walker.defaults.USER_PARAMS)
    ("user-radius-zero", OK + "user:\n  radius_m: 0\n", None,
     r"bad\.yaml:7 user\.radius_m: expected a number in \(0, inf\), got 0"),
    ("user-speed-negative", OK + "user:\n  walk_speed_mps: -1\n", None,
     r"bad\.yaml:7 user\.walk_speed_mps: expected a number in \(0, inf\), got -1"),
    ("user-timestep", OK + "user:\n  radius_m: 0.5\n  timestep_s: 2\n", None,
     r"bad\.yaml:8 user\.timestep_s: expected a number in \(0, 1\], got 2"),
    ("user-turn-per-frame", OK + "user: {turn_speed_deg_per_s: 3000, timestep_s: 0.5}\n", None,
     r"bad\.yaml:6 user\.turn_speed_deg_per_s: turn_speed_deg_per_s × timestep_s = 1500° per "
     r"frame; expected at most 360° per frame"),
    ("user-not-mapping", OK + "user: 0.5\n", None, r"bad\.yaml:6 user: expected a mapping, got "
     r"0\.5"),
    # -- path
    ("path-model", OK + "path:\n  model: rvo\n", None,
     r"bad\.yaml:7 path\.model: expected one of 'waypoints', 'orca', 'file', .*got 'rvo'"),
    ("path-min-gt-max", OK + "path:\n  min_distance_m: 3\n  max_distance_m: 2.5\n", None,
     r"bad\.yaml:7 path\.min_distance_m: expected min_distance_m <= max_distance_m, got "
     r"min_distance_m = 3 > max_distance_m = 2\.5"),
    ("path-min-gt-default-max", OK + "path: {model: orca, min_distance_m: 8}\n", None,
     r"bad\.yaml:6 path\.min_distance_m: expected min_distance_m <= max_distance_m.*= 6$"),
    ("path-waypoints-range", OK + "path: {waypoints: 0}\n", None,
     r"bad\.yaml:6 path\.waypoints: expected an integer in \[1, 100000\], got 0"),
    ("path-waypoints-fraction", OK + "path: {waypoints: 2.5}\n", None,
     r"bad\.yaml:6 path\.waypoints: expected an integer in \[1, 100000\], got 2\.5"),
    ("path-file-missing-key", OK + "path: {model: file}\n", None,
     r"bad\.yaml:6 path: missing required key 'file'"),
    ("path-file-absent", OK + "path: {model: file, file: walk.csv}\n", None,
     r"bad\.yaml:6 path\.file: path file 'walk\.csv' \(.*walk\.csv\) cannot be read: No such "
     r"file"),
    ("path-file-bad-row", OK + "path: {model: file, file: walk.csv}\n",
     {"walk.csv": "x,y\n1,1\n2;2\n"}, r"bad\.yaml:6 path\.file: path file 'walk\.csv' row 3: "
     r"expected 'x,y' \(two finite numbers"),
    ("path-file-empty", OK + "path: {model: file, file: walk.csv}\n", {"walk.csv": "x,y\n"},
     r"bad\.yaml:6 path\.file: path file 'walk\.csv' has no 'x,y' rows"),
    ("path-file-outside", OK + "path: {model: file, file: walk.csv}\n",
     {"walk.csv": "1,1\n25,1\n"}, r"bad\.yaml:6 path\.file: path file 'walk\.csv' row 2: waypoint "
     r"\(25, 1\) is not in the virtual free space"),
    # -- moving obstacles
    ("moving-radius", MO + "{radius_m: 0, motion: orca}" + ORCA, None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.radius_m: expected a number in \(0, inf\), "
     r"got 0"),
    ("moving-sides", MO + "{radius_m: 1, sides: 2, motion: orca}" + ORCA, None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.sides: expected an integer in \[3, 256\], "
     r"got 2"),
    ("moving-count", MO + "{radius_m: 1, count: 0, motion: orca}" + ORCA, None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.count: expected an integer in \[1, 1000\], "
     r"got 0"),
    ("moving-motion", MO + "{radius_m: 1, motion: fly}", None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.motion: expected one of 'orca', 'trajectory', "
     r"'waypoints', got 'fly'"),
    ("moving-not-list", OK + "  moving_obstacles: {radius_m: 1}\n", None,
     r"bad\.yaml:6 virtual\.moving_obstacles: expected a list of moving obstacles, got a mapping"),
    ("orca-in-physical", MOP + "{radius_m: 0.5, motion: orca}\n" + VIRT + ORCA, None,
     r"bad\.yaml:5 physical\.moving_obstacles\[0\]\.motion: motion 'orca' is only allowed in "
     r"virtual"),
    ("orca-without-orca-path", MO + "{radius_m: 0.5, motion: orca}\n", None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.motion: motion 'orca' needs path\.model: orca, "
     r"got path\.model: 'waypoints'"),
    ("orca-with-loop", MO + "{radius_m: 0.5, motion: orca, loop: true}" + ORCA, None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.loop: 'loop' is not used with motion 'orca'"),
    ("orca-too-big", MO + "{radius_m: 11, motion: orca}" + ORCA, None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.radius_m: a circle of radius 11 m fits "
     r"nowhere in the free space of virtual"),
    ("trajectory-missing", MO + "{radius_m: 0.5, motion: trajectory}", None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]: missing required key 'trajectory' \(needed by "
     r"motion 'trajectory'\)"),
    ("trajectory-with-speed", MO + "{radius_m: 0.5, motion: trajectory, trajectory: t.csv, "
     "speed_mps: 1}", {"t.csv": "5,5\n"}, r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.speed_mps: "
     r"'speed_mps' is not used with motion 'trajectory' \(only with motion 'waypoints'\)"),
    ("trajectory-absent", MO + "{radius_m: 0.5, motion: trajectory, trajectory: peds.csv}", None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.trajectory: trajectory file 'peds\.csv' "
     r"\(.*peds\.csv\) cannot be read: No such file or directory"),
    ("trajectory-bad-row", MO + "{radius_m: 0.5, motion: trajectory, trajectory: peds.csv}",
     {"peds.csv": "x,y\n5,5\n5,5.1\n5,5.2,1\n"}, r"bad\.yaml:7 virtual\.moving_obstacles\[0\]"
     r"\.trajectory: trajectory file 'peds\.csv' row 4: expected 'x,y' \(two finite numbers "
     r".*got '5,5\.2,1'"),
    ("trajectory-fields-compensate", MO + "{radius_m: 0.5, motion: trajectory, trajectory: "
     "peds.csv}", {"peds.csv": "x,y\n5,5,5\n5\n"}, r"trajectory file 'peds\.csv' row 2: expected "
     r"'x,y' \(two finite numbers.*the first data row is not.*not shown"),
    ("trajectory-two-headers", MO + "{radius_m: 0.5, motion: trajectory, trajectory: peds.csv}",
     {"peds.csv": "x,y\nx,y\n5,5\n"}, r"trajectory file 'peds\.csv' row 2: expected 'x,y'"),
    ("trajectory-nan", MO + "{radius_m: 0.5, motion: trajectory, trajectory: peds.csv}",
     {"peds.csv": "5,5\nnan,5\n"}, r"trajectory file 'peds\.csv' row 2: expected 'x,y' \(two "
     r"finite numbers"),
    ("trajectory-empty", MO + "{radius_m: 0.5, motion: trajectory, trajectory: peds.csv}",
     {"peds.csv": ""}, r"bad\.yaml:7 .*trajectory file 'peds\.csv' has no 'x,y' rows"),
    ("trajectory-binary", MO + "{radius_m: 0.5, motion: trajectory, trajectory: peds.csv}",
     {"peds.csv": None}, r"trajectory file 'peds\.csv' row 1: not UTF-8 text"),
    ("trajectory-outside", MO + "{radius_m: 0.5, motion: trajectory, trajectory: peds.csv}",
     {"peds.csv": "5,5\n5,6\n25,6\n"}, r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.trajectory: "
     r"trajectory file 'peds\.csv' row 3: point \(25, 6\) is outside the free space"),
    ("trajectory-near-wall", MO + "{radius_m: 0.5, motion: trajectory, trajectory: peds.csv}",
     {"peds.csv": "x,y\n5,5\n0.3,5\n"}, r"row 3: point \(0\.3, 5\) is 0\.3 m from the nearest "
     r"wall or obstacle; expected at least radius_m = 0\.5 m"),
    ("trajectory-in-obstacle", PHYS + f"  obstacles: [{SQUARE}]\n  moving_obstacles:\n"
     "    - {radius_m: 0.2, motion: trajectory, trajectory: peds.csv}\n" + VIRT,
     {"peds.csv": "5,5\n1.5,1.5\n"}, r"bad\.yaml:6 physical\.moving_obstacles\[0\]\.trajectory: "
     r"trajectory file 'peds\.csv' row 2: point \(1\.5, 1\.5\) is outside the free space"),
    ("trajectory-directory", MO + "{radius_m: 0.5, motion: trajectory, trajectory: .}", None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.trajectory: trajectory file '\.' \(.*\) is "
     r"not a regular file$"),
    ("trajectory-nul-in-name", MO + '{radius_m: 0.5, motion: trajectory, trajectory: "a\\0b"}',
     None, r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.trajectory: trajectory file 'a\\x00b' "
     r"\(.*\) cannot be read: embedded null byte"),
    ("trajectory-not-a-name", MO + "{radius_m: 0.5, motion: trajectory, trajectory: [1, 2]}",
     None, r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.trajectory: expected a file name, got a "
     r"list"),
    ("waypoints-missing", MO + "{radius_m: 0.5, motion: waypoints, speed_mps: 1}", None,
     r"bad\.yaml:7 virtual\.moving_obstacles\[0\]: missing required key 'waypoints'"),
    ("waypoints-speed-missing", MO + "{radius_m: 0.5, motion: waypoints, waypoints: [[1, 1], "
     "[5, 5]]}", None, r"bad\.yaml:7 virtual\.moving_obstacles\[0\]: missing required key "
     r"'speed_mps'"),
    ("waypoints-speed-zero", MO + "{radius_m: 0.5, motion: waypoints, speed_mps: 0, "
     "waypoints: [[1, 1], [5, 5]]}", None, r"bad\.yaml:7 virtual\.moving_obstacles\[0\]"
     r"\.speed_mps: expected a number in \(0, 100\], got 0"),
    ("waypoints-one", MO + "{radius_m: 0.5, motion: waypoints, speed_mps: 1, waypoints: [[1, 1]]}",
     None, r"bad\.yaml:7 virtual\.moving_obstacles\[0\]\.waypoints: expected a polyline of at "
     r"least 2 vertices, got 1"),
    ("waypoints-repeat", OK + "  moving_obstacles:\n    - radius_m: 0.5\n      motion: waypoints\n"
     "      speed_mps: 1\n      waypoints:\n        - [1, 1]\n        - [1, 1]\n", None,
     r"bad\.yaml:12 virtual\.moving_obstacles\[0\]\.waypoints\[1\]: vertex 1 \(1, 1\) repeats "
     r"vertex 0"),
    ("waypoint-near-wall", OK + "  moving_obstacles:\n    - radius_m: 0.5\n      motion: waypoints"
     "\n      speed_mps: 1\n      waypoints:\n        - [1, 1]\n        - [19.8, 5]\n", None,
     r"bad\.yaml:12 virtual\.moving_obstacles\[0\]\.waypoints\[1\]: waypoint 1 \(19\.8, 5\) is "
     r"0\.2 m from the nearest wall or obstacle; expected at least radius_m = 0\.5 m"),
    ("waypoint-leg-through-obstacle", OK + "  obstacles: [[[8, 8], [12, 8], [12, 12], [8, 12]]]\n"
     "  moving_obstacles:\n    - radius_m: 0.5\n      motion: waypoints\n      speed_mps: 1\n"
     "      waypoints:\n        - [2, 10]\n        - [18, 10]\n", None,
     r"bad\.yaml:12 virtual\.moving_obstacles\[0\]\.waypoints\[0\]: the leg from waypoint 0 "
     r"\(2, 10\) to waypoint 1 \(18, 10\) comes 0 m from a wall or obstacle"),
    ("waypoints-too-many-frames", MO + "{radius_m: 0.5, motion: waypoints, speed_mps: 1e-6, "
     "waypoints: [[1, 1], [5, 5]]}", None, r"bad\.yaml:7 virtual\.moving_obstacles\[0\]"
     r"\.speed_mps: walking the waypoints at 1e-06 m/s takes more than 1000000 frames"),
    ("moving-duplicate-name", MO + "{name: p, radius_m: 0.5, motion: orca}\n"
     "    - {name: p, radius_m: 0.5, motion: orca}" + ORCA, None,
     r"bad\.yaml:8 virtual\.moving_obstacles\[1\]: duplicate moving obstacle name 'p' \(also "
     r"virtual\.moving_obstacles\[0\]\)"),
    ("relative-path-without-base", None, None, r"<world>:7 virtual\.moving_obstacles\[0\]"
     r"\.trajectory: relative path 'peds\.csv' needs a base directory"),
    # -- controllers
    ("controllers-not-mapping", OK + "controllers: [vispoly]\n", None,
     r"bad\.yaml:6 controllers: expected a mapping, got a list of 1 item"),
    ("controller-settings-list", OK + "controllers:\n  vispoly: [1]\n", None,
     r"bad\.yaml:7 controllers\.vispoly: expected a mapping of controller settings \(use \{\} "
     r"for none\), got a list of 1 item"),
    ("controller-settings-null", OK + "controllers:\n  vispoly:\n", None,
     r"bad\.yaml:7 controllers\.vispoly: expected a mapping of controller settings.*got null"),
    ("controller-param-list", OK + "controllers:\n  vispoly:\n    gain: [1, 2]\n", None,
     r"bad\.yaml:8 controllers\.vispoly\.gain: expected a scalar \(a number, true/false or a "
     r"string\), got a list of 2 items"),
    ("controller-param-nan", OK + "controllers:\n  vispoly:\n    gain: .nan\n", None,
     r"bad\.yaml:8 controllers\.vispoly\.gain: expected a finite number, got nan"),
    ("controller-reset-number", OK + "controllers:\n  vispoly:\n    reset: 3\n", None,
     r"bad\.yaml:8 controllers\.vispoly\.reset: expected a reset-policy name \(a string\), got 3"),
    # -- simulation rules, reset settings, the centre
    ("simulation-unknown-key", OK + "simulation: {contct: centre}\n", None,
     r"bad\.yaml:6 simulation\.contct: unknown key 'contct' \(did you mean 'contact'\?\)"),
    ("simulation-bad-choice", OK + "simulation: {contact: point}\n", None,
     r"bad\.yaml:6 simulation\.contact: expected one of 'body', 'centre', got 'point'"),
    ("simulation-body-needs-corner", OK + "simulation:\n  facing_normal: line\n", None,
     r"bad\.yaml:7 simulation\.facing_normal: contact 'body' needs facing_normal 'corner' and "
     r"reset_escape true"),
    ("simulation-body-needs-escape", OK + "simulation: {contact: body, reset_escape: false}\n",
     None, r"bad\.yaml:6 simulation\.reset_escape: contact 'body' needs"),
    ("resets-unknown-policy", OK + "resets:\n  mr2d: {}\n", None,
     r"bad\.yaml:7 resets\.mr2d: unknown key 'mr2d' \(did you mean"),
    ("resets-unknown-param", OK + "resets:\n  mr2c: {centre: origin}\n", None,
     r"bad\.yaml:7 resets\.mr2c\.centre: unknown key 'centre' \(did you mean 'center'\?\)"),
    ("resets-bad-value", OK + "resets:\n  r2fd: {normal: edge}\n", None,
     r"bad\.yaml:7 resets\.r2fd\.normal: expected one of 'auto', 'corner', 'line', got 'edge'"),
    ("center-in-an-obstacle", PHYS + "  obstacles: [" + SQUARE + "]\n  center: [1.5, 1.5]\n" + VIRT,
     None, r"bad\.yaml:5 physical\.center: centre \(1\.5, 1\.5\) is not in the free space"),
    ("center-outside", PHYS + "  center: [11, 5]\n" + VIRT, None,
     r"bad\.yaml:4 physical\.center: centre \(11, 5\) is not in the free space"),
    ("center-on-the-wall", PHYS + "  center: [10, 5]\n" + VIRT, None,
     r"bad\.yaml:4 physical\.center: centre \(10, 5\) is not in the free space"),
    ("center-virtual", OK + "  center: [5, 5]\n", None,
     r"bad\.yaml:6 virtual\.center: only the physical environment has a centre"),
    ("center-not-a-point", PHYS + "  center: 5\n" + VIRT, None,
     r"bad\.yaml:4 physical\.center: expected a vertex \[x, y\] of two numbers"),
]


@pytest.mark.parametrize("text, files, pattern", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_malformed(tmp_path, text, files, pattern):
    if text is None:  # loads_world without base_dir
        with pytest.raises(WorldError, match=pattern):
            loads_world(MO + "{radius_m: 0.5, motion: trajectory, trajectory: peds.csv}")
        return
    if files and None in files.values():
        (tmp_path / "peds.csv").write_bytes(b"\xff\xfe5,5\n")
        files = None
    with pytest.raises(WorldError, match=pattern):
        _load(tmp_path, text, files)


def test_duplicate_key_names_both_lines():
    with pytest.raises(WorldError) as e:
        loads_world(OK + "user:\n  radius_m: 0.3\n  walk_speed_mps: 1\n  radius_m: 0.4\n",
                    source="w.yaml")
    assert str(e.value) == ("w.yaml:9 user.radius_m: duplicate key 'radius_m' (first at line 7, "
                            "again at line 9); each key may appear once")
    assert (e.value.line, e.value.key, e.value.path) == (9, "user.radius_m", "w.yaml")
    assert isinstance(e.value, ValueError)


def test_missing_file_directory_and_huge_file(tmp_path):
    with pytest.raises(WorldError, match=r"nope\.yaml: cannot read the world file: No such file"):
        load_world(tmp_path / "nope.yaml")
    with pytest.raises(WorldError, match=r"is a directory; expected a world file"):
        load_world(tmp_path)
    big = tmp_path / "big.yaml"
    big.write_bytes(b"#" * (MAX_FILE_BYTES + 1))
    with pytest.raises(WorldError, match=rf"big\.yaml: the file is {MAX_FILE_BYTES + 1} bytes; "
                       rf"expected at most {MAX_FILE_BYTES}"):
        load_world(big)
    with pytest.raises(WorldError, match="expected at most"):
        loads_world("#" * (MAX_FILE_BYTES + 1))


def test_string_source_defaults():
    with pytest.raises(WorldError, match=r"^<world>:1: missing required key 'physical'\n"
                       r"<world>:1: missing required key 'virtual'$"):
        loads_world("schema: 1\n")


@pytest.fixture
def events_read(monkeypatch):
    """How many YAML events the reader pulled (a refusal must come early, not after expansion)."""
    import walker.files.yamlfile as yamlfile

    count = [0]
    parse = yaml.parse

    def counting(*args, **kwargs):
        for ev in parse(*args, **kwargs):
            count[0] += 1
            yield ev

    monkeypatch.setattr(yamlfile.yaml, "parse", counting)
    return count


def test_alias_bomb_is_refused_quickly(events_read):
    bomb = BOMB + "".join(f"x{i}: &x{i} [*i, *i, *i, *i]\n" for i in range(30))
    with pytest.raises(WorldError, match="anchors and aliases are not supported"):
        loads_world(bomb)
    assert events_read[0] <= 10  # refused at the first anchor, nothing expanded
    with pytest.raises(WorldError, match="anchors and aliases are not supported"):
        loads_world("schema: 1\nx: *undefined\n")


def test_deep_nesting_is_refused_quickly(events_read):
    for text in ("[" * 100_000, "{a: " * 100_000, "- " * 10_000):
        events_read[0] = 0
        with pytest.raises(WorldError, match="nested more than 32 levels|not valid YAML"):
            loads_world(text)
        assert events_read[0] <= 3 * MAX_DEPTH, text[:10]  # refused at the limit, not the end


# --- fuzzing -------------------------------------------------------------------------------------
YAML_TOKENS = [*"{}[]:,-&*!|>'\"#?%@`~ \n\t.0123456789eE+abnoxy_", "schema", "physical", "virtual",
               "boundary", "obstacles", "\u00e9", "\u2028", "\ud800", "\x00", ".nan", "1e3", "yes",
               "schema: 1\n", "  ", "- ", "!!str ", "!!float ", "&a ", "*a "]
YAMLISH = st.lists(st.sampled_from(YAML_TOKENS), max_size=80).map("".join)

KEYS = ["schema", "physical", "virtual", "boundary", "obstacles", "moving_obstacles", "vertices",
        "name", "user", "path", "model", "radius_m", "motion", "count", "sides", "waypoints",
        "speed_mps", "loop", "trajectory", "controllers", "reset", "orca", "file", "timestep_s"]
LEAF = st.one_of(st.none(), st.booleans(), st.integers(-20, 20), st.floats(allow_nan=True),
                 st.sampled_from(["orca", "waypoints", "trajectory", "file", "t.csv", "yes", "",
                                  "1e3", ".inf"]))
TREE = st.recursive(LEAF, lambda kids: st.one_of(
    st.lists(kids, max_size=5), st.dictionaries(st.sampled_from(KEYS), kids, max_size=5)),
    max_leaves=40)
POINT = st.lists(st.integers(-12, 12), min_size=2, max_size=2)
RING = st.lists(POINT, min_size=0, max_size=6)
ENV = st.fixed_dictionaries({"boundary": RING}, optional={
    "obstacles": st.lists(RING, max_size=3),
    "moving_obstacles": st.lists(st.dictionaries(st.sampled_from(KEYS), LEAF, max_size=5),
                                 max_size=2)})
WORLD = st.fixed_dictionaries({"schema": st.sampled_from([1, 1, 1, 2, "1"]), "physical": ENV,
                               "virtual": ENV}, optional={"user": TREE, "path": TREE,
                                                          "controllers": TREE, "name": LEAF})
# a deadline per example: malformed input must fail fast, never hang
FUZZ = settings(max_examples=150, deadline=5000, suppress_health_check=[HealthCheck.too_slow])


def _only_world_errors(data, tmp_path: Path | None = None):
    try:
        if tmp_path is None:
            loads_world(data, source="fuzz.yaml")
        else:
            _load(tmp_path, data)
    except WorldError as e:
        assert re.match(r"^(fuzz|.*bad)\.yaml(:\d+)?[ :]", str(e)), str(e)


@FUZZ
@given(st.binary(max_size=300))
def test_fuzz_bytes(data):
    _only_world_errors(data)


@FUZZ
@given(YAMLISH)
def test_fuzz_yamlish_text(text):
    _only_world_errors(text)


@FUZZ
@given(WORLD)
def test_fuzz_structured(world):
    _only_world_errors(yaml.safe_dump(world, allow_unicode=True))


@settings(max_examples=60, deadline=5000)
@given(st.integers(0, 10_000), st.text(alphabet="[]{}:,- \n#&*!'\"x0.", min_size=1, max_size=3))
def test_fuzz_mutated_bundled_world(pos, junk):
    text = (WORLDS / "exp2.yaml").read_text()
    pos %= len(text)
    _only_world_errors(text[:pos] + junk + text[pos + len(junk):])


def test_fuzz_from_a_file(tmp_path):
    rng = np.random.default_rng(0)
    for _ in range(20):
        _only_world_errors(rng.bytes(int(rng.integers(0, 200))), tmp_path)


# --- the format documentation --------------------------------------------------------------------
DOC = Path(__file__).resolve().parents[1] / "docs" / "world-format.md"


def test_documented_example_loads(tmp_path):
    text = DOC.read_text()
    example = text.split("## A complete example", 1)[1].split("```yaml\n", 1)[1].split("```")[0]
    (tmp_path / "visitor.csv").write_text("x,y\n0,-3\n0.05,-3\n0.1,-3\n")
    w = loads_world(example, source=tmp_path / "lab-demo.yaml", base_dir=tmp_path)
    assert w.name == "lab-demo" and w.path.model == "orca" and w.path.params["rounds"] == 43
    assert [m.name for m in w.physical.moving_obstacles] == ["visitor", "guard"]
    assert len(w.virtual.moving_obstacles) == 4
    assert w.physical.spec.obstacle_names == ("obstacle 1", "desk")
    assert w.controllers["vispoly"].reset == "r2fd" and w.controllers["s2c"].params == {}


def test_every_parameter_is_documented():
    from walker.defaults import PATH_MODEL_PARAMS, USER_PARAMS
    from walker.files.worldfile import MOVING_OBSTACLE_PARAMS

    text = DOC.read_text()
    if "<!-- walker:paths -->" in text:  # the site generates the path models' table
        import importlib.util

        hook = DOC.parent / "hooks" / "walker_docs.py"
        spec = importlib.util.spec_from_file_location("walker_docs_hook", hook)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        text += mod.paths_table()
    names = [*USER_PARAMS, *MOVING_OBSTACLE_PARAMS, *PATH_MODEL_PARAMS]
    names += [n for table in PATH_MODEL_PARAMS.values() for n in table]
    missing = [n for n in names if f"`{n}`" not in text]
    assert not missing
