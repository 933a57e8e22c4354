"""OpenRDW's tracking spaces as bundled rooms (docs/model.md#openrdw-rooms): geometry, and
``walker run`` on every room with every path model."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
import shapely

import walker
from walker.cli import main
from walker.defaults import PATH_MODEL_PARAMS

ROOT = Path(__file__).resolve().parents[1]
ROOMS = sorted((ROOT / "worlds" / "rooms").glob("*.yaml"))
ENVS = ROOT / "worlds" / "environments"
OPENRDW_MODELS = ("random_turn", "turn_90", "straight", "sawtooth", "circle", "figure_eight",
                  "replay")
OBSTACLES = {  # OpenRDW Others/TrackingSpaceGenerator.cs: obstacles of layouts 1 and 2
    "rectangle": (1, 4), "triangle": (1, 10), "trapezoid": (1, 3), "cross": (1, 8), "L": (1, 2),
    "T": (1, 3)}


def test_the_rooms_are_there():
    names = {p.stem for p in ROOMS}
    assert names == {f"openrdw-{s}-{k}" for s in OBSTACLES for k in (0, 1, 2)} | {
        "openrdw-square-5"}
    assert {p.stem for p in ENVS.glob("*.yaml")} == names | {"openrdw-open"}


@pytest.mark.parametrize("room", ROOMS, ids=[p.stem for p in ROOMS])
def test_room_geometry(room):
    w = walker.load_world(room)
    shape, kind = room.stem.split("-")[1:]
    area = shapely.Polygon(w.physical.boundary).area
    if shape == "square":
        assert area == pytest.approx(25.0) and not w.physical.obstacles
    else:
        assert area == pytest.approx(400.0, abs=1e-3)  # OpenRDW's TARGET_AREA
        assert len(w.physical.obstacles) == (0, *OBSTACLES[shape])[int(kind)]
    assert shapely.Polygon(w.virtual.boundary).bounds == (-500.0, -500.0, 500.0, 500.0)
    assert not w.virtual.obstacles and w.path.model == "random_turn"


def test_room_coordinates_follow_openrdw():
    """Spot checks against TrackingSpaceGenerator.cs's formulas."""
    t = walker.load_world(ROOT / "worlds/rooms/openrdw-T-2.yaml").physical
    assert sorted(map(tuple, t.boundary.tolist())) == sorted(
        [(12.5, 5), (-12.5, 5), (-12.5, -5), (-5, -5), (-5, -20), (5, -20), (5, -5), (12.5, -5)])
    centres = sorted(shapely.Polygon(o).centroid.coords[0] for o in t.obstacles)
    assert np.allclose(centres, sorted([(0, -16), (-8.5, 0), (8.5, 0)]))
    tri = walker.load_world(ROOT / "worlds/rooms/openrdw-triangle-0.yaml").physical
    r = math.sqrt(1600 / (3 * math.sqrt(3)))
    assert tri.boundary[0] == pytest.approx([0, r], abs=1e-6)
    tz = walker.load_world(ROOT / "worlds/rooms/openrdw-trapezoid-1.yaml").physical
    w2 = math.sqrt(400 / 3)
    assert shapely.Polygon(tz.obstacles[0]).bounds == pytest.approx((-w2, -2, -w2 + 10, 1), abs=1e-6)


SHORT_M = 30.0  # path length for the run test: every model, every room, quickly


def _world_with(room: Path, model: str, tmp: Path) -> Path:
    """The room with another (short) path model, its includes made absolute (a copy outside
    worlds/)."""
    text = room.read_text().replace("../environments/", f"{ENVS}/")
    if model == "replay":
        walk = tmp / "walk.csv"
        rows = [f"{0.8 * math.cos(t / 20) * t / 2:.4f},{0.8 * math.sin(t / 20) * t / 2:.4f},{t / 2}"
                for t in range(80)]  # 40 s of a widening spiral at about 0.4 m/s
        walk.write_text("x,y,t\n" + "\n".join(rows) + "\n")
        extra = f"file: {walk}"
    else:
        extra = f"length_m: {SHORT_M:g}"
    text = text.replace("path: {model: random_turn}", f"path: {{model: {model}, {extra}}}")
    out = tmp / f"{room.stem}-{model}.yaml"
    out.write_text(text)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("room", ROOMS, ids=[p.stem for p in ROOMS])
def test_walker_run_every_room_with_every_path_model(room, tmp_path):
    for model in OPENRDW_MODELS:
        assert model in PATH_MODEL_PARAMS
        world = _world_with(room, model, tmp_path)
        out = tmp_path / model
        assert main(["run", str(world), "--controller", "s2c", "--paths", "1", "--workers", "1",
                     "--out", str(out)]) == 0, (room.stem, model)
        with open(out / "trials.csv") as f:
            [row] = list(csv.DictReader(f))
        assert row["status"] == "ok", (room.stem, model, row["status"])
        assert float(row["virtual_distance_m"]) > (10 if model == "replay" else SHORT_M - 5)


def test_a_bundled_room_runs_as_shipped(tmp_path):
    """The room file itself (its includes relative to worlds/rooms/), 400 m of random turns."""
    room = ROOT / "worlds" / "rooms" / "openrdw-square-5.yaml"
    assert main(["run", str(room), "--controller", "s2c", "--paths", "1", "--workers", "1",
                 "--out", str(tmp_path)]) == 0
    with open(tmp_path / "trials.csv") as f:
        [row] = list(csv.DictReader(f))
    assert row["status"] == "ok" and float(row["virtual_distance_m"]) > 390


def _script():
    import importlib.util

    spec = importlib.util.spec_from_file_location("openrdw_rooms", ROOT / "scripts" /
                                                  "openrdw_rooms.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_bundled_files_are_the_scripts(tmp_path, monkeypatch, capsys):
    mod = _script()
    monkeypatch.setattr(mod, "ENVS", tmp_path / "environments")
    monkeypatch.setattr(mod, "ROOMS", tmp_path / "rooms")
    mod.main([])
    for sub in ("environments", "rooms"):
        made = sorted(p.name for p in (tmp_path / sub).glob("*.yaml"))
        assert made == sorted(p.name for p in (ROOT / "worlds" / sub).glob("*.yaml"))
        for name in made:
            assert (tmp_path / sub / name).read_text() == (ROOT / "worlds" / sub / name).read_text()


def test_a_square_of_any_size(tmp_path, capsys):
    _script().main(["--square", "12.5", "--out", str(tmp_path)])
    w = walker.load_world(tmp_path / "rooms" / "openrdw-square-12.5.yaml")
    assert shapely.Polygon(w.physical.boundary).bounds == (-6.25, -6.25, 6.25, 6.25)
    assert not w.physical.obstacles
    with pytest.raises(SystemExit, match="expected a side > 0 m"):
        _script().main(["--square", "0", "--out", str(tmp_path)])


def test_walker_validate_the_rooms_folder(capsys):
    assert main(["validate", str(ROOT / "worlds" / "rooms"), str(ENVS)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(ROOMS) + len(list(ENVS.glob("*.yaml"))) and all(
        line.startswith("OK ") for line in out)


def test_the_rooms_are_bundled():
    assert walker.bundled_world("rooms/openrdw-L-1") == ROOT / "worlds" / "rooms" / "openrdw-L-1.yaml"
    assert {k for k in walker.bundled_worlds() if k.startswith("rooms/")} == {
        f"rooms/{p.stem}" for p in ROOMS}


def test_the_room_size_study():
    """worlds/studies/room-size.yaml: OpenRDW's square at 5..30 m, the standard controllers with
    the 2:1 turn and R2FD (docs/model.md#room-size-study)."""
    from walker.files.studyfile import load_study

    sf = load_study(ROOT / "worlds" / "studies" / "room-size.yaml")
    s = sf.study
    assert sf.name == "room-size" and s.paths == 20
    assert {(c.name, c.reset) for c in s.controllers} == {
        (c, r) for c in ("s2c", "s2o", "apf", "arc", "vispoly") for r in ("two_one", "r2fd")}
    assert len(s.controllers) == 10
    assert dict(s.sweep) == {"room_size_m": (5.0, 10.0, 15.0, 20.0, 25.0, 30.0)}
    [world] = s.worlds
    w = walker.load_world(world)
    assert shapely.Polygon(w.physical.boundary).bounds == (-2.5, -2.5, 2.5, 2.5)
    assert w.path.model == "random_turn" and w.path.params["length_m"] == 400


def test_experiment_paths_and_seed_override_the_study_file(tmp_path):
    study = tmp_path / "s.yaml"
    study.write_text(f"schema: 1\nworlds: [{ROOT / 'worlds' / 'empty-square.yaml'}]\n"
                     "controllers: [none]\npaths: 3\nseed: 0\n")
    assert main(["experiment", str(study), "--paths", "1", "--seed", "5", "--workers", "1",
                 "--out", str(tmp_path / "o")]) == 0
    with open(tmp_path / "o" / "trials.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(r["path"], r["seed"]) for r in rows] == [("0", "5")]


def test_a_room_bundles_with_its_environment_files(tmp_path):
    """A remote worker gets the room and both included files, in the same layout."""
    from walker.files.bundle import bundle_world, load_bundle

    room = ROOT / "worlds" / "rooms" / "openrdw-T-1.yaml"
    b = bundle_world(room)
    assert [Path(p).relative_to(ROOT / "worlds").as_posix() for p, _, _ in b.files] == [
        "rooms/openrdw-T-1.yaml", "environments/openrdw-T-1.yaml",
        "environments/openrdw-open.yaml"]
    assert b.includes == tuple(p for p, _, _ in b.files[1:])
    here, there = walker.load_world(room), load_bundle(b)
    assert np.array_equal(here.physical.boundary, there.physical.boundary)
    assert np.array_equal(here.physical.obstacles[0], there.physical.obstacles[0])
