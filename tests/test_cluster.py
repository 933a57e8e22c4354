"""Tasks carry the world itself (docs/model.md#clusters): bundles of the world file and every file
it names, checked by hash, and a real Dask scheduler and worker started in folders of their own."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from walker.errors import WorldError
from walker.files.bundle import WorldBundle, bundle_world, load_bundle
from walker.files.worldfile import load_world, world_files
from walker.simulation.experiment import ControllerSpec, Study, run_study

WALL_CLOCK = {"wall_time_s"}

LAB_WORLD = """\
schema: 1
name: lab
physical:
  boundary: [[-3, -3], [3, -3], [3, 3], [-3, 3]]
  obstacles:
    - [[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]]
  moving_obstacles:
    - motion: trajectory
      trajectory: ../common-csv/visitor.csv
      radius_m: 0.3
      loop: true
virtual:
  boundary: [[-8, -8], [8, -8], [8, 8], [-8, 8]]
path:
  model: file
  file: paths/route.csv
"""


def lab(tmp_path: Path) -> Path:
    """A world in lab/ that names a CSV below it and one beside its folder."""
    (tmp_path / "lab" / "paths").mkdir(parents=True)
    (tmp_path / "common-csv").mkdir()
    (tmp_path / "lab" / "paths" / "route.csv").write_text(
        "x,y\n0,0\n5,0\n5,5\n-5,5\n-5,-5\n4,-6\n")
    rows = [f"{-2 + 0.01 * i:.2f},-2" for i in range(400)]
    (tmp_path / "common-csv" / "visitor.csv").write_text("\n".join(rows) + "\n")
    world = tmp_path / "lab" / "lab.yaml"
    world.write_text(LAB_WORLD)
    return world


def comparable(rows):
    return [{k: v for k, v in r.items() if k not in WALL_CLOCK} for r in rows]


def test_world_files_names_every_file_the_world_reads(tmp_path):
    world = lab(tmp_path)
    assert world_files(world) == [world, tmp_path / "lab" / "paths" / "route.csv",
                                  tmp_path / "common-csv" / "visitor.csv"]


def test_a_bundle_loads_elsewhere_into_the_same_world(tmp_path):
    world = lab(tmp_path)
    bundle = bundle_world(world)
    assert [p for p, _, _ in bundle.files] == [str(world), str(tmp_path / "lab/paths/route.csv"),
                                               str(tmp_path / "common-csv/visitor.csv")]
    for _, data, sha in bundle.files:
        assert hashlib.sha256(data).hexdigest() == sha
    here = load_world(world)
    shutil.rmtree(tmp_path / "lab")  # the worker's machine has none of the files
    shutil.rmtree(tmp_path / "common-csv")
    again = load_bundle(bundle)
    assert again.name == "lab" and again.label == here.label
    assert again.physical.moving_obstacles[0].trajectory.shape == (400, 2)
    assert np.array_equal(again.physical.moving_obstacles[0].trajectory,
                          here.physical.moving_obstacles[0].trajectory)
    assert not list(tmp_path.iterdir())  # and it wrote nothing


def test_a_corrupted_bundle_is_refused(tmp_path):
    bundle = bundle_world(lab(tmp_path))
    rel, data, sha = bundle.files[1]
    bad = WorldBundle((bundle.files[0], (rel, data.replace(b"5,5", b"5,6"), sha),
                       bundle.files[2]))
    with pytest.raises(WorldError, match="route.csv.*does not match its SHA-256"):
        load_bundle(bad)


def _start(cmd: list[str], cwd: Path) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


def _address(scheduler_file: Path, proc: subprocess.Popen, timeout_s: float = 60.0) -> str:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if scheduler_file.exists():
            try:
                return json.loads(scheduler_file.read_text())["address"]
            except (ValueError, KeyError):
                pass
        if proc.poll() is not None:
            pytest.fail("the dask scheduler exited at start")
        time.sleep(0.2)
    pytest.fail("the dask scheduler did not start")


def test_real_scheduler_and_worker_in_other_folders_equal_the_serial_run(tmp_path, monkeypatch):
    pytest.importorskip("dask.distributed")
    dask = Path(sys.executable).with_name("dask")
    if not dask.exists():
        pytest.skip("the dask command is not installed beside this Python")
    lab(tmp_path)
    monkeypatch.chdir(tmp_path)
    study = Study(worlds=("lab/lab.yaml",),  # relative: meaningless in the worker's folder
                  controllers=(ControllerSpec(name="vispoly"), ControllerSpec(name="arc")),
                  paths=3, seed=5)
    serial = run_study(study, tmp_path / "serial", workers=1, slots=2)
    assert len(serial) == 6 and all(r["status"] == "ok" for r in serial)

    for folder in ("sched", "work"):
        (tmp_path / folder).mkdir()
    sfile = tmp_path / "sched" / "scheduler.json"
    procs = [_start([str(dask), "scheduler", "--port", "0", "--no-dashboard",
                     "--scheduler-file", str(sfile)], tmp_path / "sched")]
    try:
        address = _address(sfile, procs[0])
        procs.append(_start([str(dask), "worker", address, "--nworkers", "1", "--nthreads", "1",
                             "--no-dashboard", "--local-directory", str(tmp_path / "work")],
                            tmp_path / "work"))
        remote = run_study(study, tmp_path / "remote", scheduler=address, slots=2)
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
    assert comparable(remote) == comparable(serial)


def test_included_environments_and_recorded_walks_travel_with_the_world(tmp_path):
    (tmp_path / "rooms").mkdir()
    (tmp_path / "rooms" / "room.yaml").write_text(
        "schema: 1\nenvironment:\n  boundary: [[0, 0], [6, 0], [6, 6], [0, 6]]\n")
    walk = "x,y,t\n" + "".join(f"{0.05 * i},0,{0.1 * i}\n" for i in range(60))
    (tmp_path / "walks").mkdir()
    (tmp_path / "walks" / "walk.csv").write_text(walk)
    (tmp_path / "w").mkdir()
    world = tmp_path / "w" / "w.yaml"
    world.write_text("schema: 1\nphysical: {include: ../rooms/room.yaml}\n"
                     "virtual: {boundary: [[-50, -50], [50, -50], [50, 50], [-50, 50]]}\n"
                     "path: {model: replay, file: ../walks/walk.csv}\n")
    bundle = bundle_world(world)
    assert sorted(Path(p).relative_to(tmp_path).as_posix() for p, _, _ in bundle.files) == [
        "rooms/room.yaml", "w/w.yaml", "walks/walk.csv"]
    assert bundle.includes == (str(tmp_path / "rooms" / "room.yaml"),)
    for folder in ("rooms", "walks", "w"):
        shutil.rmtree(tmp_path / folder)
    from walker.paths import generate_trial

    again = load_bundle(bundle)
    assert len(generate_trial(again, 0, 0).entries) > 0
