"""The authors' random stream as a path option (docs/model.md#c-rand): ``path.rng: c_rand`` in a
world file, ``SimOptions(rng=...)`` / ``--rng``, and the same results for every schedule (serial,
parallel, resumed) although path k depends on paths 0..k−1; ARC's ``memory: run``
(docs/model.md#arc-memory), whose run is one chain, likewise."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_experiment import comparable

from walker.cli import main
from walker.controllers import make_controller
from walker.defaults import AUTHORS_SEED
from walker.errors import ConfigError, WorldError
from walker.files.worldfile import load_world, loads_world
from walker.paths import check_rng, generate_trial, path_rng
from walker.paths.authors import c_rand_trial
from walker.resets import make_reset_policy
from walker.simulation.experiment import ControllerSpec, Study, read_trials, run_study
from walker.simulation.sim import BatchSimulation, SimOptions

ROOT = Path(__file__).resolve().parents[1]
EXP1 = (ROOT / "worlds" / "exp1.yaml").read_text()


def exp1_file(tmp_path: Path, *, waypoints: int = 8, rng: str | None = "c_rand") -> str:
    """Experiment 1 with short paths (``waypoints``), its file's path section replaced."""
    extra = f"\n  waypoints: {waypoints}" + (f"\n  rng: {rng}" if rng else "")
    text = EXP1.replace("path:\n  model: waypoints", "path:\n  model: waypoints" + extra, 1)
    assert text != EXP1
    p = tmp_path / f"exp1-{waypoints}-{rng}.yaml"
    p.write_text(text)
    return str(p)


# --- the option ------------------------------------------------------------------------------------
def test_world_file_rng_selects_the_authors_stream(tmp_path):
    w = load_world(exp1_file(tmp_path))
    assert w.path.params["rng"] == "c_rand" and path_rng(w) == "c_rand"
    t = generate_trial(w, AUTHORS_SEED, 2)
    ref = c_rand_trial(w, AUTHORS_SEED, 2)
    assert t.physical_start == ref.physical_start and np.array_equal(t.entries, ref.entries)
    # the default stays numpy's: a different path, from (seed, path index) alone
    n = load_world(exp1_file(tmp_path, rng=None))
    assert n.path.params["rng"] == "numpy" and path_rng(n) == "numpy"
    assert generate_trial(n, AUTHORS_SEED, 2).physical_start != ref.physical_start


def test_the_first_paths_are_the_authors(tmp_path):
    w = load_world(exp1_file(tmp_path, waypoints=100))
    t = generate_trial(w, AUTHORS_SEED, 0)
    assert (t.virtual_start.x_m, t.virtual_start.y_m) == pytest.approx((4.500960, 0.050779),
                                                                       abs=1e-5)
    assert (t.physical_start.x_m, t.physical_start.y_m) == pytest.approx((5.122813, 3.384324),
                                                                         abs=1e-5)


def test_sim_options_force_rng_and_arithmetic(tmp_path):
    w = load_world(exp1_file(tmp_path, rng=None))
    assert SimOptions().world_for(w) is w
    forced = SimOptions(rng="c_rand", arithmetic="authors").world_for(w)
    assert forced.path.params["rng"] == "c_rand" and forced.rules.arithmetic == "authors"
    assert w.path.params["rng"] == "numpy" and w.rules.arithmetic == "float64"
    assert SimOptions(arithmetic="authors").rules_for(w).arithmetic == "authors"
    # other path models have no rng: left alone
    orca = load_world(ROOT / "worlds" / "exp4.yaml")
    assert SimOptions(rng="c_rand").world_for(orca).path.params == orca.path.params
    with pytest.raises(ValueError, match="rng"):
        SimOptions(rng="mt19937")
    with pytest.raises(ValueError, match="arithmetic"):
        SimOptions(arithmetic="float16")


PASSER_BY = """\
schema: 1
physical:
  boundary: [[-5, -5], [5, -5], [5, 5], [-5, 5]]
  moving_obstacles:
    - {radius_m: 0.3, motion: waypoints, waypoints: [[-3, 0], [3, 0]], speed_mps: 1.0}
virtual: {boundary: [[-8, -8], [8, -8], [8, 8], [-8, 8]]}
path: {model: waypoints, rng: c_rand}
"""


def test_bad_streams_are_refused(tmp_path):
    with pytest.raises(WorldError, match=r"path\.rng: .*without moving obstacles; physical has 1"):
        loads_world(PASSER_BY)
    with pytest.raises(WorldError, match=r"path\.rng.*expected one of 'numpy', 'c_rand'"):
        loads_world(EXP1.replace("model: waypoints", "model: waypoints\n  rng: mt19937", 1))
    w = load_world(exp1_file(tmp_path))
    with pytest.raises(ConfigError, match="2\\*\\*32"):
        check_rng(w, "c_rand", 2**32)
    with pytest.raises(ConfigError, match="'waypoints' path model"):
        check_rng(load_world(ROOT / "worlds" / "exp4.yaml"), "c_rand", 0)
    with pytest.raises(ConfigError, match="one user"):
        BatchSimulation(w, make_controller("arc"), make_reset_policy("r2fd"), seed=1,
                        options=SimOptions(users=2))


def test_the_manifest_records_forced_streams(tmp_path):
    world = exp1_file(tmp_path, rng=None)
    specs = (ControllerSpec(name="arc"),)
    plain = Study(worlds=(world,), controllers=specs, paths=1, seed=1).manifest()
    assert "rng" not in plain and "arithmetic" not in plain  # old folders keep their manifest
    forced = Study(worlds=(world,), controllers=specs, paths=1, seed=1,
                   options=SimOptions(rng="c_rand", arithmetic="authors")).manifest()
    assert (forced["rng"], forced["arithmetic"]) == ("c_rand", "authors")
    out = tmp_path / "out"
    run_study(Study(worlds=(world,), controllers=specs, paths=1, seed=1,
                    options=SimOptions(rng="c_rand")), out, workers=1)
    assert json.loads((out / "study.json").read_text())["rng"] == "c_rand"
    with pytest.raises(ConfigError, match="differs in: rng"):
        run_study(Study(worlds=(world,), controllers=specs, paths=1, seed=1), out, workers=1)


# --- every schedule gives the serial result ---------------------------------------------------------
def _study(world: str, paths: int, names=("vispoly", "arc")) -> Study:
    return Study(worlds=(world,), controllers=tuple(ControllerSpec(name=n) for n in names),
                 paths=paths, seed=AUTHORS_SEED, options=SimOptions(arithmetic="authors"))


def test_c_rand_parallel_and_resumed_runs_equal_the_serial_run(tmp_path):
    world = exp1_file(tmp_path)
    serial = run_study(_study(world, 6), tmp_path / "serial", workers=1, slots=2)
    parallel = run_study(_study(world, 6), tmp_path / "parallel", workers=2, slots=2)
    assert len(serial) == 12 and all(r["status"] == "ok" for r in serial)
    assert comparable(parallel) == comparable(serial)
    out = tmp_path / "resumed"
    run_study(_study(world, 3), out, workers=1, slots=2)  # an interrupted run: paths 0..2 only
    ran = []
    resumed = run_study(_study(world, 6), out, workers=2, slots=1,
                        on_results=lambda batch: ran.extend(r.path for r in batch))
    assert sorted(ran) == [3, 3, 4, 4, 5, 5]
    assert comparable(resumed) == comparable(serial)
    # path k is the stream's path k, whichever paths a process drew before
    by = {(r["controller"], int(r["path"])): r for r in serial}
    assert float(by[("arc", 5)]["virtual_distance_m"]) == pytest.approx(
        generate_trial(load_world(world), AUTHORS_SEED, 5).virtual_length_m, abs=1e-6)


def test_compare_cli_workers_2_equals_workers_1(tmp_path, capsys):
    world = exp1_file(tmp_path)
    args = ["compare", world, "--controllers", "vispoly,arc", "--paths", "4", "--seed",
            str(AUTHORS_SEED), "--rng", "c_rand", "--slots", "2"]
    assert main([*args, "--workers", "1", "--out", str(tmp_path / "w1")]) == 0
    assert main([*args, "--workers", "2", "--out", str(tmp_path / "w2")]) == 0
    a, b = read_trials(tmp_path / "w1" / "trials.csv"), read_trials(tmp_path / "w2" / "trials.csv")
    assert len(a) == 8 and comparable(a) == comparable(b)
    assert json.loads((tmp_path / "w2" / "study.json").read_text())["rng"] == "c_rand"
    capsys.readouterr()


def test_cli_refuses_c_rand_where_it_cannot_draw(tmp_path, capsys):
    out = str(tmp_path / "o")
    assert main(["run", str(ROOT / "worlds" / "exp4.yaml"), "--controller", "arc", "--rng",
                 "c_rand", "--paths", "1", "--out", out]) == 2
    assert "'waypoints' path model" in capsys.readouterr().err
    assert main(["run", exp1_file(tmp_path), "--controller", "arc", "--seed", str(2**32),
                 "--paths", "1", "--out", out]) == 2  # the world file's c_rand, a too-big seed
    assert "2**32" in capsys.readouterr().err


# --- ARC's memory across paths: one chain ------------------------------------------------------------
def _memory_sim(world, n_slots: int, arithmetic: str = "authors") -> BatchSimulation:
    return BatchSimulation(world, make_controller("arc", memory="run"),
                           make_reset_policy("r2fd"), seed=AUTHORS_SEED, n_slots=n_slots,
                           options=SimOptions(arithmetic=arithmetic))


def _row(r):
    return {k: v for k, v in r.row().items() if k != "wall_time_s"}


def test_arc_memory_run_is_one_chain_for_any_schedule(tmp_path):
    from walker.simulation import sim as S

    w = load_world(exp1_file(tmp_path, waypoints=6))
    S._CHAINS.clear()
    shuffled = sorted(_memory_sim(w, 3).run([4, 1, 3, 0, 2]), key=lambda r: r.path)
    S._CHAINS.clear()
    one = _memory_sim(w, 1)  # its world has the forced arithmetic: the float32 expansion
    chain = list(one.run_trials(generate_trial(one.world, AUTHORS_SEED, k) for k in range(5)))
    assert [_row(r) for r in shuffled] == [_row(r) for r in chain]
    # the memory matters: path 1 starts from path 0's L_prev and its first frame is redirected
    plain = BatchSimulation(w, make_controller("arc"), make_reset_policy("r2fd"),
                            seed=AUTHORS_SEED, n_slots=1, options=SimOptions(arithmetic="authors"))
    alone = list(plain.run([1]))[0]
    assert _row(chain[0]) == _row(list(plain.run([0]))[0])  # path 0: nothing carried yet
    assert alone.physical_distance_m != chain[1].physical_distance_m
    with pytest.raises(ValueError, match="one slot"):
        list(_memory_sim(w, 2).run_trials(generate_trial(w, AUTHORS_SEED, k) for k in range(2)))


def test_arc_memory_run_parallel_equals_serial(tmp_path):
    world = exp1_file(tmp_path, waypoints=6)
    spec = (ControllerSpec(name="arc", params=(("memory", "run"),)),)
    st = Study(worlds=(world,), controllers=spec, paths=5, seed=AUTHORS_SEED,
               options=SimOptions(arithmetic="authors"))
    serial = run_study(st, tmp_path / "serial", workers=1, slots=2)
    parallel = run_study(st, tmp_path / "parallel", workers=2, slots=1)
    assert comparable(serial) == comparable(parallel) and len(serial) == 5
