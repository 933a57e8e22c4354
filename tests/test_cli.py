"""The ``walker`` command: outputs, and one-line errors with exit status 2."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

import walker
from walker.cli import main
from walker.simulation.sim import RESULT_FIELDS

ROOT = Path(__file__).resolve().parent.parent
WORLDS = sorted((ROOT / "worlds").glob("*.yaml"))


def test_validate_bundled_worlds(capsys):
    assert main(["validate", *map(str, WORLDS)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out == [f"OK {w}" for w in WORLDS]


def test_validate_broken_world_one_line_per_mistake(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("schema: 1\nphysical:\n  boundary: [[0, 0], [1, 0]]\nvirtual: {}\n")
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2
    assert err[0].startswith(f"walker: error: {bad}:3 physical.boundary")
    assert err[1] == f"walker: error: {bad}:4 virtual: missing required key 'boundary'"


def test_validate_unknown_controller_in_world(tmp_path, capsys):
    src = (ROOT / "worlds" / "empty-square.yaml").read_text()
    bad = tmp_path / "w.yaml"
    bad.write_text(src + "\ncontrollers:\n  nonee: {}\n")
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "unknown controller 'nonee' (did you mean 'none'?)" in err
    assert f"{bad}:" in err and "controllers.nonee" in err


def test_run_writes_trials(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["run", str(ROOT / "worlds/exp1.yaml"), "--controller", "none", "--paths", "2",
                 "--seed", "1", "--out", str(out), "--workers", "1", "--trace"]) == 0
    rows = list(csv.DictReader(open(out / "trials.csv")))
    assert [r["path"] for r in rows] == ["0", "1"]
    assert list(rows[0]) == list(RESULT_FIELDS)
    for r in rows:
        assert r["status"] == "ok"
        assert 300 < float(r["virtual_distance_m"]) < 420
        assert int(r["resets"]) > 50  # no redirection in a cluttered room: many resets
    traces = sorted((out / "traces").glob("*.csv"))
    assert len(traces) == 2
    head = traces[0].read_text().splitlines()[0]
    assert head.startswith("frame,t_s,phys_x,phys_y,phys_heading_rad,virt_x,virt_y")
    assert "resets mean" in capsys.readouterr().out


def test_a_traced_run_with_several_users_keeps_every_users_trace(tmp_path):
    """One trace file per user of each path: the users of a path do not overwrite each other's."""
    out = tmp_path / "users"
    assert main(["run", str(ROOT / "worlds/empty-square.yaml"), "--controller", "none",
                 "--paths", "1", "--users", "2", "--seed", "1", "--out", str(out),
                 "--workers", "1", "--trace"]) == 0
    names = sorted(p.name for p in (out / "traces").glob("*.csv"))
    assert names == ["empty-square_none_users2_path0000_user0.csv",
                     "empty-square_none_users2_path0000_user1.csv"]
    first, second = ((out / "traces" / n).read_text().splitlines()[1] for n in names)
    assert first != second  # two users, two walks


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--controller", "vispolyy"], "unknown controller 'vispolyy'"),
        (["--controller", "none", "--paths", "0"], "--paths: expected a positive integer"),
        (["--controller", "none", "--seed", "x"], "--seed: expected a non-negative integer"),
        (["--controller", "none", "--param", "oops"], "expected NAME=VALUE"),
        (["--controller", "none", "--param", "gain=2"], "unknown parameter 'gain'"),
        (["--controller", "none", "--reset", "r2d"], "unknown reset policy 'r2d'"),
    ],
)
def test_run_bad_arguments(tmp_path, capsys, args, message):
    code = main(["run", str(ROOT / "worlds/exp1.yaml"), "--out", str(tmp_path / "o"), *args])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_run_unwritable_out(capsys):
    code = main(["run", str(ROOT / "worlds/exp1.yaml"), "--controller", "none", "--paths", "1",
                 "--out", "/proc/walker-cannot-write-here"])
    assert code == 2
    assert "cannot write to output folder" in capsys.readouterr().err


def test_a_folder_of_another_version_is_refused_naming_it(tmp_path, capsys):
    """Resuming a folder an older walker wrote says which version wrote it and what changed in
    trials.csv's columns since (walker.simulation.results.COLUMN_HISTORY)."""
    out = tmp_path / "o"
    base = ["run", str(ROOT / "worlds/exp1.yaml"), "--paths", "1", "--out", str(out),
            "--workers", "1", "--controller", "none"]
    assert main(base) == 0
    capsys.readouterr()
    manifest = json.loads((out / "study.json").read_text())
    manifest["walker"] = "0.2.0"
    (out / "study.json").write_text(json.dumps(manifest))
    assert main(base) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert f"{out}: written by walker 0.2.0; this is walker {walker.__version__}" in err
    assert "0.3.0 added guarded_resets, pause_releases, max_distance_to_center_m" in err


def test_the_trials_columns_are_recorded_in_their_history():
    """A change of trials.csv's columns must add a COLUMN_HISTORY line (and a CHANGELOG entry):
    these are the columns of the newest line's version."""
    from walker.simulation.results import COLUMN_HISTORY

    assert RESULT_FIELDS[:8] == ("world", "controller", "reset_policy", "users", "path", "user",
                                 "seed", "resets")
    assert len(RESULT_FIELDS) == 43 and COLUMN_HISTORY[-1][0] == "0.3.0", (
        "trials.csv's columns changed: add a line to walker.simulation.results.COLUMN_HISTORY "
        "and to CHANGELOG.md, then update this test")
    version, added, removed = COLUMN_HISTORY[-1]
    assert set(added) <= set(RESULT_FIELDS) and not set(removed) & set(RESULT_FIELDS)
    assert version in (ROOT / "CHANGELOG.md").read_text()


def test_run_refuses_a_folder_of_another_study(tmp_path, capsys):
    out = tmp_path / "o"
    base = ["run", str(ROOT / "worlds/exp1.yaml"), "--paths", "1", "--out", str(out),
            "--workers", "1"]
    assert main([*base, "--controller", "none", "--seed", "1"]) == 0
    assert main([*base, "--controller", "none", "--seed", "2"]) == 2
    assert "different study" in capsys.readouterr().err


def test_console_script_no_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "walker.cli", "validate", str(tmp_path / "x")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1


def test_bench_one_trial_rows(capsys):
    from walker.cli import main

    assert main(["bench", "--rows", "trial", "--controllers", "arc,none", "--trial-paths", "1",
                 "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "arc frames/s, exp1, one trial alone" in out and "≥ 90,000" in out and "1 slot" in out
    assert "none frames/s" not in out  # only controllers with a one-trial target


def test_bench_prints_every_row(capsys):
    from walker.cli import main

    assert main(["bench", "--controllers", "none", "--paths", "1", "--slots", "1",
                 "--repeats", "1", "--memory-paths", "2", "--paper-paths", "0", "--users", "2",
                 "--waypoints", "2", "--edges", "20", "--frames-edges", "200",
                 "--queries", "10"]) == 0
    out = capsys.readouterr().out
    for row in ("none frames/s, exp1, one core", "visibility polygon, exp1 physical room",
                "visibility polygon, exp2 virtual room (46 edges)", "memory growth",
                "none user-frames/s with 2 users, exp2 physical room",
                "visibility query, office floor, 20 edges, new index"):
        assert row in out


def test_bench_scaling_rows(capsys, tmp_path):
    from walker.cli import main

    png = tmp_path / "scaling.png"
    assert main(["bench", "--rows", "scaling", "--edges", "20,200", "--frames-edges", "200",
                 "--queries", "20", "--paths", "1", "--slots", "1", "--repeats", "1",
                 "--waypoints", "2", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    lines = [ln for ln in out.splitlines() if ln.startswith(("visibility query", "vispoly"))]
    want = [f"visibility query, {kind}, {e} edges, {algo}"
            for kind in ("office floor", "city block") for e in (20, 200)
            for algo in ("old sweep", "new index")]
    assert [ln.split("  ")[0] for ln in lines[:-1]] == want, out
    assert lines[-1].startswith("vispoly frames/s, 200-edge virtual city block, exp1 physical")
    assert "x the sweep; ray cast" in out and "1 paths, 1 slots" in lines[-1]
    assert "frames/s, exp1" not in out and "memory" not in out
    assert png.stat().st_size > 10_000
    assert main(["bench", "--rows", "scaling", "--edges", "10"]) == 2
    assert "expected edge counts of at least 20" in capsys.readouterr().err


def test_bench_users_rows(capsys):
    from walker.cli import main

    assert main(["bench", "--rows", "users", "--controllers", "arc", "--users", "1,2",
                 "--waypoints", "3", "--paths", "2", "--slots", "2", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    lines = [ln for ln in out.splitlines() if "user-frames/s" in ln]
    assert len(lines) == 2, out
    assert "arc user-frames/s with 1 user, exp2 physical room" in lines[0]
    assert "arc user-frames/s with 2 users, exp2 physical room" in lines[1]
    assert "2 trials × 2, 3-waypoint paths; 2 trials in lockstep (4 user slots)" in lines[1]
    assert "frames/s, exp1" not in out and "visibility" not in out and "memory" not in out
    assert main(["bench", "--rows", "users,speed"]) == 2
    assert "expected some of frames,trial,visibility,memory,paper,users" in capsys.readouterr().err


def test_reset_params_and_hull_check_reach_the_simulation(tmp_path, capsys):
    from walker.cli import main
    from walker.simulation.experiment import read_trials

    args = ["run", "worlds/exp1.yaml", "--controller", "arc", "--paths", "1", "--seed", "2",
            "--workers", "1"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    assert main([*args, "--hull-check", "--reset-param", "normal=corner",
                 "--out", str(tmp_path / "b")]) == 0
    a = read_trials(tmp_path / "a" / "trials.csv")[0]
    b = read_trials(tmp_path / "b" / "trials.csv")[0]
    assert b["controller"] == "arc[reset.normal=corner]" and b["status"] == "ok"
    assert a["resets"] != b["resets"]
    assert int(a["collisions"]) > 0 and int(b["collisions"]) == 0  # centre-only vs whole body
    manifest = (tmp_path / "b" / "study.json").read_text()
    assert '"hull_check": true' in manifest
    capsys.readouterr()
    assert main([*args, "--reset-param", "norml=line", "--out", str(tmp_path / "c")]) == 2
    assert "'normal'" in capsys.readouterr().err  # did you mean


def test_world_error_survives_pickling():
    import pickle

    from walker.errors import WorldError

    e = pickle.loads(pickle.dumps(WorldError("bad", path="a.yaml", line=3, key="user.radius_m")))
    assert (str(e), e.reason, e.path, e.line, e.key) == (
        "a.yaml:3 user.radius_m: bad", "bad", "a.yaml", 3, "user.radius_m")


def test_top_level_usage_error_is_one_clean_line(capsys):
    from walker.cli import main

    assert main(["frobnicate"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "(see 'walker --help')" in err


# --- failures are loud, and reports survive them ---------------------------------------------------
FAILING_PLUGIN = """
from walker.controllers.none import NoRedirection

STARTED = []  # trials started in this process: the first one fails


class Faulty(NoRedirection):
    \"\"\"The first trial of the process fails after 50 frames; the others walk.\"\"\"

    name = "faulty"
    PARAMS = {}

    def decide(self, obs):
        self.frames = getattr(self, "frames", 0) + 1
        if self.frames > 50 and self.fail:
            raise RuntimeError("the controller broke")
        return super().decide(obs)

    def start_trial(self, slot):
        self.fail = not STARTED
        STARTED.append(slot)
"""


@pytest.fixture()
def faulty(tmp_path, monkeypatch):
    (tmp_path / "faulty_plugin.py").write_text(FAILING_PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "faulty_plugin", raising=False)  # a fresh STARTED
    yield "faulty_plugin:Faulty"
    sys.modules.pop("faulty_plugin", None)


def test_run_with_failed_trials_says_so_and_exits_1(tmp_path, capsys, faulty):
    from walker.cli import main

    code = main(["run", "worlds/empty-square.yaml", "--controller", faulty, "--paths", "2",
                 "--slots", "1", "--workers", "1", "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert code == 1
    assert out.splitlines()[-1].startswith("2 trials: 1 ok, 1 error")


def test_compare_with_failed_trials_reports_the_paired_rest(tmp_path, capsys, faulty):
    from walker.cli import main

    code = main(["compare", "worlds/empty-square.yaml", "--controllers", f"{faulty},arc",
                 "--paths", "2", "--slots", "1", "--workers", "1", "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert code == 1 and "4 trials: 3 ok, 1 error" in out
    report = (tmp_path / "out" / "report.md").read_text()
    assert "1 paired path (1 excluded" in report and "the robust ANOVA and the contrasts" in report
    assert f"| {faulty} | 0 | error: RuntimeError: the controller broke" in report
    stats = json.loads((tmp_path / "out" / "stats.json").read_text())
    assert stats["paired_paths"] == 1 and len(stats["excluded_trials"]) == 1
    assert (tmp_path / "out" / "boxplot.png").stat().st_size > 0


def test_compare_with_one_path_explains_why_there_are_no_statistics(tmp_path, capsys):
    from walker.cli import main

    code = main(["compare", "worlds/empty-square.yaml", "--controllers", "arc,none", "--paths",
                 "1", "--workers", "1", "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert code == 0 and "2 trials: 2 ok" in out
    report = (tmp_path / "out" / "report.md").read_text()
    assert "1 paired path." in report and "need at least 2" in report
    assert "| arc |" in report  # the descriptive table is still there


def test_list_summaries_are_plain_text():
    from walker.cli.listing import _first_line, listing

    class Doc:
        """Uses :func:`~walker.simulate`, :mod:`walker.paths`, ``apf_grad`` and `chords`."""

    assert _first_line(Doc) == "Uses simulate, walker.paths, apf_grad and chords"
    assert "`" not in listing(brief=True)
