"""Environment files and ``include`` (docs/world-format.md#environment-files)."""

from __future__ import annotations

import numpy as np
import pytest

import walker
from walker.cli import main
from walker.errors import WorldError
from walker.files.worldfile import load_environment

VIRTUAL = "virtual: {boundary: [[0, 0], [20, 0], [20, 20], [0, 20]]}\n"
ROOM = """schema: 1
name: lab
environment:
  boundary: [[0, 0], [10, 0], [10, 10], [0, 10]]
  obstacles:
    - [[4, 4], [6, 4], [6, 6], [4, 6]]
"""


def write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_include_equals_the_inline_environment(tmp_path):
    write(tmp_path / "envs" / "lab.yaml", ROOM)
    w = walker.load_world(write(tmp_path / "worlds" / "w.yaml",
                                "schema: 1\nphysical: {include: ../envs/lab.yaml}\n" + VIRTUAL))
    inline = walker.loads_world("schema: 1\nphysical: {boundary: [[0, 0], [10, 0], [10, 10], "
                                "[0, 10]], obstacles: [[[4, 4], [6, 4], [6, 6], [4, 6]]]}\n"
                                + VIRTUAL)
    assert np.array_equal(w.physical.boundary, inline.physical.boundary)
    assert np.array_equal(w.physical.obstacles[0], inline.physical.obstacles[0])
    assert w.physical.center == inline.physical.center
    assert w.name == "w"  # the world's name, not the environment file's


def test_keys_beside_include_replace_the_included_ones(tmp_path):
    write(tmp_path / "lab.yaml", ROOM)
    w = walker.load_world(write(tmp_path / "w.yaml", "schema: 1\nphysical: {include: lab.yaml, "
                                "center: [1, 1], obstacles: []}\n" + VIRTUAL))
    assert w.physical.center == (1.0, 1.0) and w.physical.obstacles == ()


def test_nested_include_and_relative_trajectories(tmp_path):
    write(tmp_path / "a" / "walk.csv", "x,y\n1,1\n2,2\n")
    write(tmp_path / "a" / "inner.yaml", ROOM.replace(
        "  obstacles:", "  moving_obstacles:\n    - {radius_m: 0.3, motion: trajectory, "
        "trajectory: walk.csv}\n  obstacles:"))
    write(tmp_path / "b" / "outer.yaml", "schema: 1\nenvironment: {include: ../a/inner.yaml}\n")
    w = walker.load_world(write(tmp_path / "w.yaml",
                                "schema: 1\nvirtual: {include: b/outer.yaml}\n"
                                "physical: {boundary: [[0, 0], [9, 0], [9, 9], [0, 9]]}\n"))
    assert w.virtual.moving_obstacles[0].trajectory.tolist() == [[1, 1], [2, 2]]
    assert len(w.virtual.obstacles) == 1


@pytest.mark.parametrize(("files", "world", "match"), [
    ({}, "physical: {include: nope.yaml}",
     r"^w.yaml:2 physical.include: cannot read environment file 'nope.yaml' \(.*nope.yaml\): No "
     r"such file or directory$"),
    ({"a.yaml": "schema: 1\nenvironment: {include: b.yaml}\n",
      "b.yaml": "schema: 1\nenvironment:\n  include: a.yaml\n"},
     "physical: {include: a.yaml}",
     r"^b.yaml:3 environment.include: environment file 'a.yaml' includes itself \(a.yaml -> "
     r"b.yaml -> a.yaml\); expected files that do not include each other in a cycle \(included "
     r"by a.yaml:2 environment.include\)$"),
    ({"s.yaml": "schema: 1\nenvironment: {include: s.yaml}\n"}, "physical: {include: s.yaml}",
     r"^s.yaml:2 environment.include: environment file 's.yaml' includes itself"),
    ({"bad.yaml": ROOM.replace("[[4, 4], [6, 4]", "[[9, 9], [12, 9]")},
     "physical: {include: bad.yaml}",
     r"^bad.yaml:6 environment.obstacles\[0\]: obstacle crosses physical.boundary .* \(included by "
     r"w.yaml:2 physical.include\)$"),
    ({"v2.yaml": ROOM.replace("schema: 1", "schema: 2")}, "physical: {include: v2.yaml}",
     r"^v2.yaml:1 schema: unsupported schema version 2; expected 1 .*\(included by w.yaml:2"),
    ({"w2.yaml": "schema: 1\nphysical: {boundary: [[0, 0], [1, 0], [1, 1]]}\n"},
     "physical: {include: w2.yaml}",
     r"^w2.yaml:2 physical: unknown key 'physical' .*\(included by w.yaml:2 physical.include\)$"),
    ({"e.yaml": "schema: 1\n"}, "physical: {include: e.yaml}",
     r"^e.yaml:1: missing required key 'environment'"),
    ({"c.yaml": ROOM + "  center: [1, 1]\n"}, "physical: {boundary: [[0, 0], [9, 0], [9, 9], "
     "[0, 9]]}\nvirtual: {include: c.yaml}",
     r"^c.yaml:7 environment.center: only the physical environment has a centre"),
    ({}, "physical: {include: [a.yaml]}",
     r"^w.yaml:2 physical.include: expected an environment file name, got a list of 1 item$"),
    ({"lab.yaml": ROOM}, "physical: {include: lab.yaml, walls: []}",
     r"^w.yaml:2 physical.walls: unknown key 'walls'"),
])
def test_include_errors_are_one_line(tmp_path, monkeypatch, files, world, match):
    monkeypatch.chdir(tmp_path)
    for name, text in files.items():
        write(tmp_path / name, text)
    body = f"schema: 1\n{world}\n" + ("" if "virtual" in world else VIRTUAL)
    write(tmp_path / "w.yaml", body)
    with pytest.raises(WorldError, match=match) as e:
        walker.load_world("w.yaml")
    assert "\n" not in str(e.value)


def test_include_depth_is_bounded(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for k in range(12):
        write(tmp_path / f"e{k}.yaml", f"schema: 1\nenvironment: {{include: e{k + 1}.yaml}}\n")
    write(tmp_path / "e12.yaml", ROOM)
    write(tmp_path / "w.yaml", "schema: 1\nphysical: {include: e0.yaml}\n" + VIRTUAL)
    with pytest.raises(WorldError, match=r"environment.include: includes are nested more than 8"):
        walker.load_world("w.yaml")


def test_validate_and_load_an_environment_file(tmp_path, capsys):
    f = write(tmp_path / "lab.yaml", ROOM)
    assert load_environment(f).spec.obstacle_names == ("obstacle 1",)
    assert main(["validate", str(f)]) == 0
    bad = write(tmp_path / "bad.yaml", ROOM.replace("[6, 6], [4, 6]", "[4, 6], [6, 6]"))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml:6 environment.obstacles[0]: polygon is invalid (self-intersection" in err
    assert "included by" not in err


def test_a_changed_environment_file_changes_the_study(tmp_path):
    from walker.simulation.experiment import ControllerSpec, Study

    env = write(tmp_path / "envs" / "lab.yaml", ROOM)
    w = write(tmp_path / "w.yaml", "schema: 1\nphysical: {include: envs/lab.yaml}\n" + VIRTUAL)

    def manifest():
        return Study(worlds=(str(w),), controllers=(ControllerSpec(name="none"),),
                     paths=1, seed=0).manifest()["worlds"]

    before = manifest()
    assert before[0]["includes"][0]["file"] == "lab.yaml"
    write(env, ROOM.replace("[6, 6]", "[6, 7]"))
    assert manifest() != before
    plain = write(tmp_path / "p.yaml", "schema: 1\nphysical: {boundary: [[0, 0], [9, 0], [9, 9], "
                  "[0, 9]]}\n" + VIRTUAL)
    s = Study(worlds=(str(plain),), controllers=(ControllerSpec(name="none"),), paths=1, seed=0)
    assert "includes" not in s.manifest()["worlds"][0]  # worlds without includes: as before


def test_bundled_rooms_include_their_environments():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "worlds"
    for room in sorted((root / "rooms").glob("*.yaml")):
        text = room.read_text()
        assert f"physical: {{include: ../environments/{room.stem}.yaml}}" in text
        assert "virtual: {include: ../environments/openrdw-open.yaml}" in text
