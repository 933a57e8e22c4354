"""World files with several mistakes, tabs, quoted numbers and round obstacles, through the command
line (``walker validate``, ``walker run``) and the API (``load_world``, ``loads_world``)."""

from __future__ import annotations

import csv
import math
import pickle
import re
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon

from walker.cli import main
from walker.errors import MAX_PROBLEMS_SHOWN, WorldError
from walker.files.worldfile import load_environment, load_world, loads_world

PHYS = "schema: 1\nphysical:\n  boundary: [[0, 0], [10, 0], [10, 10], [0, 10]]\n"  # lines 1-3
VIRT = "virtual:\n  boundary: [[0, 0], [20, 0], [20, 20], [0, 20]]\n"
OK = PHYS + VIRT  # lines 1-5

MESSY = """\
schema: 1
colour: blue
user:
  radius_m: "0.5"
  walk_speed_mps: -1
physical:
  boundary: [[0, 0], [10, 0], [10, 10], [0, 10]]
  obstacles:
    - [[1, 1], [2, 1]]
    - {name: pillar, circle: {center: [5, 5], radius_m: 0, sides: 2}}
    - [[7, 7], [8, 7], [8, 8]]
virtual:
  boundary: [[0, 0], [20, 0], [20, 20], [0, 20]]
  walls: []
path:
  min_distance_m: x
simulation:
  contact: sideways
"""
MESSY_LINES = [  # (line, key, part of the reason), in the order of the file
    (2, "colour", "unknown key 'colour'"),
    (4, "user.radius_m", "radius_m is the string '0.5' (quoted); write 0.5 without quotes"),
    (5, "user.walk_speed_mps", "expected a number in (0, inf), got -1"),
    (9, "physical.obstacles[0]", "expected a ring of at least 3 vertices, got 2"),
    (10, "physical.obstacles[1].circle.radius_m", "got 0"),
    (10, "physical.obstacles[1].circle.sides", "expected an integer in [3, 256], got 2"),
    (14, "virtual.walls", "unknown key 'walls'"),
    (16, "path.min_distance_m", "expected a number in (0, inf), got 'x'"),
    (18, "simulation.contact", "got 'sideways'"),
]


def _write(tmp_path, text: str, name: str = "bad.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _argv(command: str, world, tmp_path) -> list[str]:
    if command == "validate":
        return ["validate", str(world)]
    return ["run", str(world), "--controller", "none", "--paths", "1", "--workers", "1",
            "--out", str(tmp_path / "out")]


def _error_lines(capsys) -> list[str]:
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err + cap.out
    lines = cap.err.splitlines()
    assert lines and all(line.startswith("walker: error: ") for line in lines), cap.err
    return [line.removeprefix("walker: error: ") for line in lines]


def _check(lines: list[str], path, expected) -> None:
    assert len(lines) == len(expected), "\n".join(lines)
    for line, (row, key, reason) in zip(lines, expected, strict=True):
        assert line.startswith(f"{path}:{row} {key}: "), line
        assert reason in line, line


# --- several mistakes ----------------------------------------------------------------------------
@pytest.mark.parametrize("command", ["validate", "run"])
def test_every_independent_mistake_is_a_line(tmp_path, capsys, command):
    world = _write(tmp_path, MESSY)
    assert main(_argv(command, world, tmp_path)) == 2
    _check(_error_lines(capsys), world, MESSY_LINES)
    assert not (tmp_path / "out").exists()


def test_the_api_raises_one_error_with_every_mistake(tmp_path):
    world = _write(tmp_path, MESSY)
    with pytest.raises(WorldError) as info:
        load_world(world)
    e = info.value
    _check(str(e).splitlines(), world, MESSY_LINES)
    assert [(p.line, p.key) for p in e.problems] == [(r, k) for r, k, _ in MESSY_LINES]
    assert all("\n" not in str(p) for p in e.problems)
    assert (e.path, e.line, e.key) == (str(world), 2, "colour")  # the first mistake's
    back = pickle.loads(pickle.dumps(e))  # errors cross process boundaries (workers, Dask)
    assert str(back) == str(e) and len(back.problems) == len(e.problems)


def test_a_mapping_reports_every_mistake_without_lines():
    world = {"schema": 1, "physical": {"boundary": [[0, 0], [4, 0], [4, 4], [0, 4]], "wall": 1},
             "virtual": {"boundary": [[0, 0], [9, 0], [9, 9], [0, 9]]},
             "user": {"radius_m": "0.3", "count": 0}}
    with pytest.raises(WorldError) as info:
        load_world(world)
    assert str(info.value).splitlines() == [  # in reading order: the user comes first
        "<world> user.radius_m: radius_m is the string '0.3'; give 0.3, not a string",
        "<world> user.count: expected an integer in [1, 64], got 0",
        "<world> physical.wall: unknown key 'wall' (expected one of: boundary, center, "
        "moving_obstacles, obstacles)",
    ]


@pytest.mark.parametrize("command", ["validate", "run"])
def test_many_mistakes_are_cut_after_the_limit(tmp_path, capsys, command):
    n = MAX_PROBLEMS_SHOWN + 5
    world = _write(tmp_path, PHYS + "  obstacles:\n" + "    - [[1, 1], [2, 2]]\n" * n + VIRT)
    assert main(_argv(command, world, tmp_path)) == 2
    lines = _error_lines(capsys)
    assert len(lines) == MAX_PROBLEMS_SHOWN + 1
    for i, line in enumerate(lines[:-1]):
        assert line.startswith(f"{world}:{5 + i} physical.obstacles[{i}]: expected a ring"), line
    assert lines[-1] == "... and 5 more"
    with pytest.raises(WorldError) as info:
        load_world(world)
    assert len(info.value.problems) == n
    assert str(info.value).splitlines()[-1] == "... and 5 more"


@pytest.mark.parametrize("text, expected", [
    # a bad user: the room checks that need its radius are skipped (no "does not fit" line)
    (OK + "user: {radius_m: -1}\n  \n", [(6, "user.radius_m", "got -1")]),
    # an obstacle across the boundary: the free space is wrong, so the fit is not checked
    (PHYS + "  obstacles: [[[-1, -1], [11, -1], [11, 11], [-1, 11]]]\n" + VIRT,
     [(4, "physical.obstacles[0]", "obstacle crosses physical.boundary")]),
    # an unknown path model: its parameters cannot be checked
    (OK + "path: {model: zigzag, min_distance_m: x}\n", [(6, "path.model", "got 'zigzag'")]),
    # an unsupported schema: the rest of the file is in another format, its keys are not named
    ("schema: 2\ncolour: blue\n", [(1, "schema", "unsupported schema version 2")]),
])
def test_a_mistake_stops_the_checks_that_depend_on_it(tmp_path, capsys, text, expected):
    world = _write(tmp_path, text)
    assert main(["validate", str(world)]) == 2
    lines = _error_lines(capsys)
    _check(lines, world, expected)


def test_mistakes_of_an_included_file_name_it(tmp_path):
    _write(tmp_path, "schema: 1\nenvironment:\n  boundary: [[0, 0], [9, 0], [9, 9], [0, 9]]\n"
           "  obstacles: [[[1, 1], [2, 1]]]\n  walls: 3\n", "lab.yaml")
    world = _write(tmp_path, "schema: 1\nphysical: {include: lab.yaml}\n" + VIRT
                   + "user: {radius_m: 0}\n")
    with pytest.raises(WorldError) as info:
        load_world(world)
    lines = str(info.value).splitlines()
    assert len(lines) == 3, lines
    lab = tmp_path / "lab.yaml"
    assert lines[0].startswith(f"{world}:5 user.radius_m: ")
    assert lines[1].startswith(f"{lab}:4 environment.obstacles[0]: expected a ring")
    assert lines[2].startswith(f"{lab}:5 environment.walls: unknown key 'walls'")
    assert all(line.endswith(f"(included by {world}:2 physical.include)") for line in lines[1:])


# --- tabs ----------------------------------------------------------------------------------------
TABBED = "schema: 1\nphysical:\n\tboundary: [[0, 0], [4, 0], [4, 4], [0, 4]]\n"


@pytest.mark.parametrize("command", ["validate", "run"])
def test_a_tab_in_the_indentation_is_named(tmp_path, capsys, command):
    world = _write(tmp_path, TABBED)
    assert main(_argv(command, world, tmp_path)) == 2
    assert _error_lines(capsys) == [f"{world}:3: a tab in the indentation (YAML allows only "
                                    "spaces)"]


@pytest.mark.parametrize("text, line", [
    (TABBED, 3),
    ("schema: 1\nphysical:\n  boundary:\n  \t- [0, 0]\n", 4),  # spaces, then a tab
    ("schema: 1\nuser:\n  radius_m: 0.3\n\tcount: 2\n", 4),
    ("schema: 1\r\nuser:\r\n\tcount: 2\r\n", 3),
])
def test_tabs_are_named_by_the_api(text, line):
    with pytest.raises(WorldError, match=rf"^w\.yaml:{line}: a tab in the indentation \(YAML "
                       r"allows only spaces\)$"):
        loads_world(text, source="w.yaml")


def test_a_tab_elsewhere_is_not_blamed():
    loads_world(OK + "name:\tlab\n")  # a tab between a key and its value is allowed
    with pytest.raises(WorldError, match=r"^w\.yaml:7: not valid YAML"):
        loads_world(OK + "name: [lab\n", source="w.yaml")


# --- quoted numbers ------------------------------------------------------------------------------
@pytest.mark.parametrize("text, where, reason", [
    ("user:\n  radius_m: \"0.5\"\n", "7 user.radius_m", "radius_m is the string '0.5' (quoted); "
     "write 0.5 without quotes"),
    ("user: {count: '2'}\n", "6 user.count", "count is the string '2' (quoted); write 2 without "
     "quotes"),
    ("simulation: {reset_escape: 'false'}\n", "6 simulation.reset_escape", "reset_escape is the "
     "string 'false' (quoted); write false without quotes"),
    ("user: {radius_m: '-1'}\n", "6 user.radius_m", "radius_m is the string '-1' (quoted); "
     "expected a number in (0, inf) without quotes"),
])
@pytest.mark.parametrize("command", ["validate", "run"])
def test_a_quoted_number_says_so(tmp_path, capsys, command, text, where, reason):
    world = _write(tmp_path, OK + text)
    assert main(_argv(command, world, tmp_path)) == 2
    assert _error_lines(capsys) == [f"{world}:{where}: {reason}"]
    with pytest.raises(WorldError, match=f"^{re.escape(f'{world}:{where}: {reason}')}$"):
        load_world(world)


def test_a_quoted_coordinate_says_so():
    text = "schema: 1\nphysical:\n  boundary: [[0, 0], ['4', 0], [4, 4], [0, 4]]\n" + VIRT
    with pytest.raises(WorldError, match=re.escape(
            "w.yaml:3 physical.boundary[1][0]: boundary[1][0] is the string '4' (quoted); write "
            "4 without quotes")):
        loads_world(text, source="w.yaml")


def test_a_quoted_word_is_not_called_a_number():
    with pytest.raises(WorldError, match=r"user\.radius_m: expected a number in \(0, inf\), got "
                       r"'big'$"):
        loads_world(OK + "user: {radius_m: 'big'}\n")


# --- round obstacles -----------------------------------------------------------------------------
def _circle_world(circle: str, where: str = "physical") -> str:
    room = (f"{where}:\n  boundary: [[0, 0], [10, 0], [10, 10], [0, 10]]\n  obstacles:\n"
            f"    - {{name: pillar, circle: {circle}}}\n")
    other = "virtual" if where == "physical" else "physical"
    return f"schema: 1\n{room}{other}:\n  boundary: [[0, 0], [20, 0], [20, 20], [0, 20]]\n"


@pytest.mark.parametrize("sides", [3, 4, 7, 16, 64, 256])
@pytest.mark.parametrize("where", ["physical", "virtual"])
def test_a_circle_is_a_polygon_around_it(sides, where):
    cx, cy, r = 5.0, 4.0, 1.25
    w = loads_world(_circle_world(f"{{center: [{cx}, {cy}], radius_m: {r}, sides: {sides}}}",
                                  where))
    env = getattr(w, where)
    assert env.spec.obstacle_names == ("pillar",)
    ring = np.asarray(env.obstacles[0])
    assert ring.shape == (sides, 2)
    poly = Polygon(ring)
    assert poly.is_valid and poly.exterior.is_ccw
    # vertex i at angle 2πi/n from +x, counter-clockwise, r / cos(π/n) from the centre
    angles = np.arctan2(ring[:, 1] - cy, ring[:, 0] - cx) % (2 * math.pi)
    np.testing.assert_allclose(angles, 2 * math.pi * np.arange(sides) / sides, atol=1e-12)
    np.testing.assert_allclose(np.hypot(ring[:, 0] - cx, ring[:, 1] - cy),
                               r / math.cos(math.pi / sides), rtol=1e-12)
    # the edges touch the circle: the polygon contains it, and its area is n r² tan(π/n)
    circle = Point(cx, cy).buffer(r, quad_segs=256)
    assert circle.difference(poly).area < 1e-12 * circle.area
    assert shapely.distance(Point(cx, cy), poly.exterior) == pytest.approx(r, rel=1e-12)
    assert poly.area == pytest.approx(sides * r * r * math.tan(math.pi / sides), rel=1e-12)
    assert math.pi * r * r <= poly.area <= math.pi * r * r / math.cos(math.pi / sides) ** 2


def test_the_free_space_keeps_out_of_the_circle():
    w = loads_world(_circle_world("{center: [5, 5], radius_m: 1, sides: 8}"))
    for a in np.linspace(0, 2 * math.pi, 100, endpoint=False):
        x, y = 5 + math.cos(a), 5 + math.sin(a)  # every point of the circle is inside
        assert Polygon(w.physical.obstacles[0]).buffer(1e-9).contains(Point(x, y))


@pytest.mark.parametrize("circle, key, reason", [
    ("{center: [5, 5], radius_m: 1, sides: 2}", "circle.sides", "expected an integer in [3, 256], "
     "got 2"),
    ("{center: [5, 5], radius_m: 1, sides: 2.5}", "circle.sides", "expected an integer"),
    ("{center: [5, 5], radius_m: 1, sides: 257}", "circle.sides", "expected an integer in "
     "[3, 256], got 257"),
    ("{center: [5, 5], radius_m: 1, sides: '8'}", "circle.sides", "sides is the string '8' "
     "(quoted); write 8 without quotes"),
    ("{center: [5, 5], radius_m: 0, sides: 8}", "circle.radius_m", "got 0"),
    ("{center: [5, 5], radius_m: -1, sides: 8}", "circle.radius_m", "got -1"),
    ("{center: [5, 5], radius_m: .inf, sides: 8}", "circle.radius_m", "expected a finite number"),
    ("{center: [5, 5], radius_m: .nan, sides: 8}", "circle.radius_m", "expected a finite number"),
    ("{center: [5], radius_m: 1, sides: 8}", "circle.center", "expected a vertex [x, y] of two "
     "numbers, got a list of 1 item"),
    ("{center: [5, .nan], radius_m: 1, sides: 8}", "circle.center[1]", "finite"),
    ("{center: [5, x], radius_m: 1, sides: 8}", "circle.center[1]", "got 'x'"),
    ("{center: [5, 5], sides: 8}", "circle", "missing required key 'radius_m'"),
    ("{center: [5, 5], radius_m: 1, sides: 8, colour: red}", "circle.colour", "unknown key "
     "'colour'"),
    ("[5, 5, 1]", "circle", "expected a mapping, got a list of 3 items"),
    ("{center: [9.5, 5], radius_m: 1, sides: 8}", "", "obstacle crosses physical.boundary"),
])
@pytest.mark.parametrize("command", ["validate", "run"])
def test_a_bad_circle_is_named(tmp_path, capsys, command, circle, key, reason):
    world = _write(tmp_path, _circle_world(circle))
    assert main(_argv(command, world, tmp_path)) == 2
    lines = _error_lines(capsys)
    head = f"{world}:5 physical.obstacles[0]{'.' if key else ''}{key}: "
    assert len(lines) == 1 and lines[0].startswith(head) and reason in lines[0], lines
    with pytest.raises(WorldError, match=re.escape(head[len(str(world)):]) + ".*"
                       + re.escape(reason)):
        load_world(world)


def test_every_mistake_of_a_circle_is_named():
    with pytest.raises(WorldError) as info:
        loads_world(_circle_world("{center: [5, x], radius_m: 0, sides: 1}"), source="w.yaml")
    assert [p.key for p in info.value.problems] == [
        f"physical.obstacles[0].circle.{k}" for k in ("center[1]", "radius_m", "sides")]


@pytest.mark.parametrize("obstacle, reason", [
    ("{name: pillar}", "missing required key 'vertices' (or 'circle', for a round obstacle)"),
    ("{vertices: [[1, 1], [2, 1], [2, 2]], circle: {center: [5, 5], radius_m: 1, sides: 8}}",
     "expected 'vertices' or 'circle', not both"),
])
def test_an_obstacle_has_vertices_or_a_circle(obstacle, reason):
    text = PHYS + f"  obstacles:\n    - {obstacle}\n" + VIRT
    with pytest.raises(WorldError, match=rf"^w\.yaml:5 physical\.obstacles\[0\]: "
                       rf"{re.escape(reason)}$"):
        loads_world(text, source="w.yaml")


def test_a_circle_in_an_environment_file(tmp_path, capsys):
    env = _write(tmp_path, "schema: 1\nenvironment:\n  boundary: [[0, 0], [9, 0], [9, 9], [0, 9]]\n"
                 "  obstacles:\n    - circle: {center: [3, 3], radius_m: 0.5, sides: 12}\n",
                 "lab.yaml")
    ring = np.asarray(load_environment(env).obstacles[0])
    assert ring.shape == (12, 2)
    assert Polygon(ring).contains(Point(3, 3).buffer(0.5 - 1e-9))
    world = _write(tmp_path, "schema: 1\nphysical: {include: lab.yaml}\n" + VIRT, "w.yaml")
    assert main(["validate", str(world)]) == 0
    assert load_world(world).physical.obstacles[0].tolist() == ring.tolist()
    env.write_text(env.read_text().replace("sides: 12", "sides: 0"))
    assert main(["validate", str(world)]) == 2
    (line,) = _error_lines(capsys)
    assert line.startswith(f"{env}:5 environment.obstacles[0].circle.sides: expected an integer")
    assert line.endswith(f"(included by {world}:2 physical.include)")


def test_a_run_walks_around_a_circle(tmp_path, capsys):
    world = _write(tmp_path, _circle_world("{center: [5, 5], radius_m: 1.5, sides: 24}"), "w.yaml")
    out = tmp_path / "out"
    assert main(["run", str(world), "--controller", "none", "--paths", "1", "--workers", "1",
                 "--out", str(out)]) == 0
    with open(out / "trials.csv", newline="") as f:
        (row,) = csv.DictReader(f)
    assert row["status"] == "ok" and float(row["collisions"]) == 0.0, row


def test_the_documented_example_prints_what_the_docs_say(tmp_path, capsys, monkeypatch):
    doc = (Path(__file__).resolve().parents[1] / "docs" / "world-format.md").read_text()
    errors = doc.split("## Errors", 1)[1]
    world = errors.split("```yaml\n", 1)[1].split("```", 1)[0]
    shown = errors.split("```text\n", 1)[1].split("```", 1)[0].splitlines()
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.yaml").write_text(world)
    for argv in (["validate", "bad.yaml"], ["run", "bad.yaml", "--controller", "none", "--out",
                                            "out"]):
        assert main(argv) == 2
        assert capsys.readouterr().err.splitlines() == shown
    with pytest.raises(WorldError) as info:
        load_world("bad.yaml")
    assert str(info.value).splitlines() == [line.removeprefix("walker: error: ") for line in shown]
