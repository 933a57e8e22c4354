"""The experiment runner and its commands: paired design, serial = parallel = Dask,
crash-safe resumable results, SIGINT/SIGKILL, a dying worker, study files, compare/paper reports."""

from __future__ import annotations

import csv
import json
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

import pytest

from walker.cli import main
from walker.files.studyfile import loads_study
from walker.simulation.experiment import ControllerSpec, Study, read_trials, run_study

REPO = Path(__file__).resolve().parent.parent
WALL_CLOCK = {"wall_time_s"}  # the only columns allowed to differ between identical runs

SMALL_WORLD = """\
schema: 1
name: small
physical:
  boundary: [[-3, -3], [3, -3], [3, 3], [-3, 3]]
  obstacles:
    - [[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]]
virtual:
  boundary: [[-8, -8], [8, -8], [8, 8], [-8, 8]]
path:
  model: waypoints
  waypoints: {waypoints}
"""


def small_world(tmp_path: Path, waypoints: int = 6) -> str:
    p = tmp_path / f"small-{waypoints}.yaml"
    p.write_text(SMALL_WORLD.format(waypoints=waypoints))
    return str(p)


def comparable(rows):
    return [{k: v for k, v in r.items() if k not in WALL_CLOCK} for r in rows]


def study(world: str, paths: int = 6, names=("vispoly", "arc")) -> Study:
    return Study(worlds=(world,), controllers=tuple(ControllerSpec(name=n) for n in names),
                 paths=paths, seed=3)


def test_paired_paths_serial_equals_parallel(tmp_path):
    world = small_world(tmp_path)
    serial = run_study(study(world), tmp_path / "serial", workers=1, slots=2)
    parallel = run_study(study(world), tmp_path / "parallel", workers=2, slots=2)
    assert len(serial) == 12 and all(r["status"] == "ok" for r in serial)
    assert comparable(serial) == comparable(parallel)
    # paired design: path k has the same virtual path for every controller
    by = {(r["controller"], r["path"]): r for r in serial}
    for k in range(6):
        assert by[("vispoly", str(k))]["virtual_distance_m"] == by[("arc", str(k))]["virtual_distance_m"]


def test_dask_local_cluster_equals_serial(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    world = small_world(tmp_path)
    serial = run_study(study(world, 4), tmp_path / "serial", workers=1, slots=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        rows = run_study(study(world, 4), tmp_path / "dask", scheduler=cluster.scheduler_address,
                         slots=2)
    assert comparable(rows) == comparable(serial)


def test_resume_skips_finished_trials_and_recovers_a_torn_line(tmp_path):
    world = small_world(tmp_path)
    full = run_study(study(world), tmp_path / "full", workers=1, slots=2)
    out = tmp_path / "part"
    run_study(study(world, paths=3), out, workers=1, slots=2)
    # simulate a kill in the middle of writing a row
    with open(out / "trials.csv", "a") as fh:
        fh.write("small,arc,r2fd,5,3,12")
    calls = []
    rows = run_study(study(world), out, workers=1, slots=2,
                     on_results=lambda batch: calls.extend(r.path for r in batch))
    assert sorted(calls) == [3, 3, 4, 4, 5, 5]  # only the missing paths ran
    assert comparable(rows) == comparable(full)


def _rows_in(path: Path) -> int:
    try:
        return max(len(path.read_text().splitlines()) - 1, 0)
    except FileNotFoundError:
        return 0


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_killed_compare_keeps_every_finished_trial_and_resumes(tmp_path, sig):
    world = small_world(tmp_path, waypoints=8)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "walker.cli", "compare", world, "--controllers", "arc,none",
           "--paths", "24", "--seed", "1", "--slots", "1", "--workers", "2", "--out", str(out)]
    log = open(tmp_path / "stderr.txt", "w+")  # noqa: SIM115 (a pipe would outlive a killed parent)
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=log, text=True)
    deadline = time.monotonic() + 120
    while _rows_in(out / "trials.csv") < 4 and time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail("finished before it could be interrupted")
        time.sleep(0.05)
    proc.send_signal(sig)
    proc.wait(timeout=60)
    log.seek(0)
    err = log.read()
    if sig == signal.SIGINT:
        assert proc.returncode == 130 and "resume" in err and "Traceback" not in err
    else:
        assert proc.returncode == -signal.SIGKILL
    kept = read_trials(out / "trials.csv") if (out / "trials.csv").exists() else []
    assert len({(r["controller"], r["path"]) for r in kept}) == len(kept)  # no duplicates
    done = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    ref = subprocess.run([*cmd[:-1], str(tmp_path / "ref")], cwd=REPO, capture_output=True,
                         text=True, timeout=300)
    assert ref.returncode == 0, ref.stderr
    resumed = read_trials(out / "trials.csv")
    assert len(resumed) == 48
    assert comparable(resumed) == comparable(read_trials(tmp_path / "ref" / "trials.csv"))
    for r in kept:  # finished trials were kept as they were
        assert r in resumed


class _Crashing:
    """Stands in for BatchSimulation in a forked worker: path 2 kills its process."""

    def __init__(self, *args, **kwargs):
        from walker.simulation.sim import BatchSimulation

        self.sim = BatchSimulation(*args, **kwargs)

    def __getattr__(self, name):
        return getattr(self.sim, name)

    def run(self, paths):
        if 2 in paths:
            os._exit(3)
        return self.sim.run(paths)

    def run_trials(self, trials):
        trials = list(trials)
        if any(t.path_index == 2 for t in trials):
            os._exit(3)
        return self.sim.run_trials(trials)


@pytest.mark.skipif(sys.platform != "linux", reason="needs fork-started workers")
def test_a_dying_worker_fails_only_its_trial(tmp_path, monkeypatch):
    import walker.simulation.experiment as experiment

    monkeypatch.setattr(experiment, "BatchSimulation", _Crashing)
    world = small_world(tmp_path)
    rows = run_study(study(world, 5, names=("arc",)), tmp_path / "out", workers=2, slots=1)
    status = {int(r["path"]): r["status"] for r in rows}
    assert sorted(status) == [0, 1, 2, 3, 4]
    assert status[2].startswith("error: the worker process died")
    assert all(status[p] == "ok" for p in (0, 1, 3, 4))


def test_compare_writes_report_stats_and_boxplot(tmp_path, capsys):
    world = small_world(tmp_path)
    out = tmp_path / "cmp"
    rc = main(["compare", world, "--controllers", "vispoly,arc,none", "--paths", "8",
               "--seed", "2", "--out", str(out), "--workers", "1", "--slots", "4"])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "small-6: median resets vispoly" in printed and "F(" in printed
    stats = json.loads((out / "stats.json").read_text())
    assert stats["controllers"] == ["vispoly", "arc", "none"]
    m = stats["metrics"]["resets"]
    assert {d["controller"] for d in m["descriptive"]} == {"vispoly", "arc", "none"}
    assert len(m["contrasts"]) == 3 and m["anova"]["df1"] > 0
    rows = read_trials(out / "trials.csv")
    med = sorted(int(r["resets"]) for r in rows if r["controller"] == "arc")
    assert m["descriptive"][1]["median"] == (med[3] + med[4]) / 2
    report = (out / "report.md").read_text()
    assert "| vispoly vs arc |" in report and "Resets per virtual metre" in report
    png = (out / "boxplot.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000


def test_compare_refuses_duplicates_and_unknown_names(tmp_path, capsys):
    world = small_world(tmp_path)
    assert main(["compare", world, "--controllers", "arc,arc", "--paths", "2",
                 "--out", str(tmp_path / "a")]) == 2
    assert "listed twice" in capsys.readouterr().err
    assert main(["compare", world, "--controllers", "arc,vispolly", "--paths", "2",
                 "--out", str(tmp_path / "b")]) == 2
    assert "did you mean 'vispoly'" in capsys.readouterr().err


def test_study_file_runs_and_validates(tmp_path, capsys):
    world = small_world(tmp_path)
    f = tmp_path / "study.yaml"
    f.write_text(f"schema: 1\nname: mini\nworlds: [{Path(world).name}]\ncontrollers:\n"
                 "  - arc\n  - {name: vispoly, params: {bisector: angular}}\npaths: 4\nseed: 1\n")
    rc = main(["experiment", str(f), "--out", str(tmp_path / "out"), "--workers", "1"])
    assert rc == 0, capsys.readouterr().err
    rows = read_trials(tmp_path / "out" / "trials.csv")
    assert {r["controller"] for r in rows} == {"arc", "vispoly[bisector=angular]"}
    assert (tmp_path / "out" / "report.md").exists()


@pytest.mark.parametrize("body, message", [
    ("", "the file is empty"),
    ("- a\n- b\n", "expected a mapping at the top level"),
    ("schema: 1\nworlds: [w.yaml]\n", "missing required key 'controllers'"),
    ("schema: 1\nworlds: [nope.yaml]\ncontrollers: [arc]\n", "no such world file"),
    ("schema: 1\nworlds: [w.yaml]\ncontrollers: [arcc]\n", "did you mean 'arc'"),
    ("schema: 1\nworlds: [w.yaml]\ncontrollers: [{name: arc, params: {threshold: 1}}]\n",
     "threshold"),
    ("schema: 1\nworlds: [w.yaml]\ncontrollers: [arc]\npaths: 0\n", "paths"),
    ("schema: 1\nworlds: [w.yaml]\ncontrollers: [arc]\npaths: true\n", "paths"),
    ("schema: 1\nworlds: [w.yaml]\ncontrollers: [arc]\nseeds: 1\n", "did you mean 'seed'"),
    ("schema: 1\nworlds: [w.yaml]\ncontrollers: [arc, arc]\n", "listed twice"),
])
def test_bad_study_files_name_line_and_key(tmp_path, body, message):
    (tmp_path / "w.yaml").write_text(SMALL_WORLD.format(waypoints=4))
    from walker.errors import WorldError

    with pytest.raises(WorldError, match=message) as e:
        loads_study(body, source="s.yaml", base_dir=tmp_path)
    assert str(e.value).startswith("s.yaml")


def test_paper_command_writes_table_next_to_published_values(tmp_path, capsys):
    out = tmp_path / "paper"
    rc = main(["paper", "--paths", "3", "--experiments", "exp2", "--out", str(out),
               "--workers", "2", "--slots", "3"])
    assert rc == 0
    text = (out / "paper.md").read_text()
    with open(out / "trials.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 12
    # walker's own column comes from this run's trials, the paper's from the published table
    for c in ("vispoly", "arc", "apf", "s2c"):
        median = statistics.median(int(r["resets"]) for r in rows if r["controller"] == c)
        published = {"vispoly": "87", "arc": "95"}.get(c, "> 150")
        assert f"| exp2 | {c} | {median:g} | {published} |" in text
    from walker.analysis.stats import format_sig

    stats = json.loads((out / "stats.json").read_text())
    [arc] = [c for c in stats["metrics"]["resets"]["contrasts"]
             if (c["group1"], c["group2"]) == ("vispoly", "arc")]
    assert f"| exp2 | Vis-Poly vs ARC | {format_sig(arc['psihat'])} |" in text


def test_a_moved_output_folder_and_world_copy_still_resume(tmp_path):
    world = small_world(tmp_path)
    first = run_study(study(world, paths=2), tmp_path / "a", workers=1)
    (tmp_path / "a").rename(tmp_path / "b")
    moved = tmp_path / "elsewhere"
    moved.mkdir()
    copy = moved / Path(world).name
    copy.write_bytes(Path(world).read_bytes())
    ran = []
    rows = run_study(study(str(copy), paths=2), tmp_path / "b", workers=1,
                     on_results=lambda batch: ran.extend(batch))
    assert ran == [] and comparable(rows) == comparable(first)
    copy.write_text(Path(world).read_text() + "# changed\n")  # other content: another study
    from walker.errors import ConfigError

    with pytest.raises(ConfigError, match="different study"):
        run_study(study(str(copy), paths=2), tmp_path / "b", workers=1)


def test_compare_tests_any_metric(tmp_path, capsys):
    out = tmp_path / "m"
    assert main(["compare", "worlds/empty-square.yaml", "--controllers", "arc,none", "--paths", "3",
                 "--workers", "1", "--metric", "injected_rotation_deg", "--out", str(out)]) == 0
    report = (out / "report.md").read_text()
    assert "## Injected rotation deg" in report
    stats = json.loads((out / "stats.json").read_text())
    none = [d for d in stats["metrics"]["injected_rotation_deg"]["descriptive"]
            if d["controller"] == "none"]
    assert none[0]["median"] == 0.0  # no redirection injects nothing
    assert (out / "boxplot-injected_rotation_deg.png").stat().st_size > 0
    for row in read_trials(out / "trials.csv"):  # every number is written as a plain number
        for name, text in row.items():
            if name not in ("world", "controller", "reset_policy", "status"):
                float(text)
    capsys.readouterr()
    assert main(["compare", "worlds/empty-square.yaml", "--paths", "1", "--metric", "resets_pm",
                 "--out", str(tmp_path / "n")]) == 2
    assert "unknown metric 'resets_pm'" in capsys.readouterr().err


def test_a_study_sweeps_room_size_resets_and_path_models(tmp_path):
    study = tmp_path / "sweep.yaml"
    study.write_text(f"schema: 1\nworlds: [{REPO / 'worlds' / 'empty-square.yaml'}]\n"
                     "controllers: [arc, none]\npaths: 2\n"
                     "sweep:\n  room_size_m: [6, 12]\n  reset: [two_one, r2fd]\n")
    assert main(["experiment", str(study), "--workers", "2", "--out", str(tmp_path / "o")]) == 0
    rows = read_trials(tmp_path / "o" / "trials.csv")
    assert {r["world"] for r in rows} == {"empty-square[room_size_m=6]",
                                          "empty-square[room_size_m=12]"}
    assert {r["controller"] for r in rows} == {"arc[reset=two_one]", "arc[reset=r2fd]",
                                               "none[reset=two_one]", "none[reset=r2fd]"}
    assert len(rows) == 2 * 4 * 2
    small = [int(r["resets"]) for r in rows if r["world"].endswith("=6]")]
    big = [int(r["resets"]) for r in rows if r["world"].endswith("=12]")]
    assert sum(small) > sum(big)  # a smaller room needs more resets
    text = (tmp_path / "o" / "sweep.md").read_text()
    assert "| controller | 6 | 12 |" in text and "| arc[reset=r2fd] |" in text
    assert (tmp_path / "o" / "sweep-empty-square-room_size_m-resets.png").stat().st_size > 0


@pytest.mark.parametrize(("body", "message"), [
    ("sweep: {room_size_m: [0]}", r"s\.yaml:5 sweep\.room_size_m\[0\]: expected a number in \(0"),
    ("sweep: {reset: [r2d]}", r"sweep\.reset\[0\]: unknown reset policy 'r2d'"),
    ("sweep: {path_model: [orka]}", r"sweep\.path_model\[0\]: unknown path model 'orka'"),
    ("sweep: {size: [1]}", r"s\.yaml:5 sweep\.size: unknown key 'size'"),
    ("sweep: {reset: [r2fd, r2fd]}", r"sweep\.reset: a value is listed twice"),
])
def test_bad_sweeps_are_one_line(tmp_path, body, message):
    from walker.errors import WorldError

    text = ("schema: 1\nworlds: [w.yaml]\ncontrollers: [arc]\npaths: 1\n" + body + "\n")
    (tmp_path / "w.yaml").write_text((REPO / "worlds" / "empty-square.yaml").read_text())
    with pytest.raises(WorldError, match=message):
        loads_study(text, source="s.yaml", base_dir=tmp_path)


def test_controllers_share_a_task_and_each_path_is_generated_once(tmp_path, monkeypatch):
    import walker.simulation.sim as sim_module

    world = small_world(tmp_path)
    calls = []
    real = sim_module.generate_trial  # what BatchSimulation.generate draws paths with
    monkeypatch.setattr(sim_module, "generate_trial",
                        lambda w, seed, k: calls.append(k) or real(w, seed, k))
    rows = run_study(study(world, 4, names=("vispoly", "arc", "s2c")), tmp_path / "one",
                     workers=1, slots=2)
    assert sorted(calls) == [0, 1, 2, 3]  # not once per controller
    assert len(rows) == 12 and all(r["status"] == "ok" for r in rows)
    monkeypatch.setattr(sim_module, "generate_trial", real)
    alone = [run_study(study(world, 4, names=(n,)), tmp_path / n, workers=1, slots=2)
             for n in ("vispoly", "arc", "s2c")]
    assert comparable(rows) == comparable(sorted((r for a in alone for r in a),
                                                 key=lambda r: (r["controller"], int(r["path"]))))
