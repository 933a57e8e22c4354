"""The fault and hostile-input campaign's cases, one section per finding (numbered as found).

Nothing lost or mixed (concurrent runs into one folder, kills while repairing trials.csv, full
disks, worlds sharing a file name, files changed between runs); nothing run that was not asked
for (import paths named in files); nothing read that was not named, nor quoted from a file named
by mistake (what a worker loads, password-like files on every route); limits and one-line
errors (absurd path counts and times, CSVs of blank lines, bad schedulers, damaged output
folders, walker import targets, an empty --out). Each test reproduces the case through the
command line (a second process) or by failing the file system call where the fault strikes.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import walker
from walker.errors import ConfigError
from walker.simulation import experiment as E
from walker.simulation import results as R
from walker.simulation.experiment import ControllerSpec, Study, read_trials, run_study

REPO = Path(__file__).resolve().parent.parent

_ROOMS = """\
physical:
  boundary: [[-3, -3], [3, -3], [3, 3], [-3, 3]]
virtual:
  boundary: [[-8, -8], [8, -8], [8, 8], [-8, 8]]
"""
WORLD = "schema: 1\nname: faults\n" + _ROOMS + "path:\n  model: waypoints\n  waypoints: {waypoints}\n"


def _world(tmp_path: Path, waypoints: int = 6) -> str:
    path = tmp_path / "faults.yaml"
    path.write_text(WORLD.format(waypoints=waypoints))
    return str(path)


def _study(world: str, paths: int = 4) -> Study:
    return Study(worlds=(world,), controllers=(ControllerSpec(name="s2c"),), paths=paths, seed=0)


def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "walker.cli", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=300, **kw)


# --- 1. two runs into one folder -----------------------------------------------------------------
def test_a_second_run_into_a_held_folder_is_refused_and_keeps_its_rows(tmp_path):
    world = _world(tmp_path)
    out = tmp_path / "out"
    assert _cli("run", world, "--controller", "s2c", "--paths", "3", "--out", str(out)).returncode == 0
    before = (out / "trials.csv").read_bytes()
    with open(out / E.LOCK_FILE, "a+") as fh:  # another run holds the folder
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        fh.seek(0)
        fh.truncate()
        fh.write("4242\n")
        fh.flush()
        proc = _cli("run", world, "--controller", "s2c", "--paths", "6", "--out", str(out))
        with pytest.raises(ConfigError, match="another walker run is writing"):
            run_study(_study(world, paths=6), out, workers=1)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().splitlines() == [
        f"walker: error: {out}: another walker run is writing to this folder (process 4242); "
        "wait for it to finish, or use another --out"]
    assert (out / "trials.csv").read_bytes() == before  # untouched
    # the folder is free again once the holder is gone
    assert _cli("run", world, "--controller", "s2c", "--paths", "6", "--out",
                str(out)).returncode == 0
    assert len(read_trials(out / "trials.csv")) == 6


def test_concurrent_runs_into_one_folder_lose_no_trial(tmp_path):
    """The campaign's case: a 10-path run and a 6-path run started 0.3 s apart into one folder.
    Whichever way they interleave (one refused while the other writes, or one resuming after the
    other), every trial a finished run reports is kept, once."""
    world = _world(tmp_path, waypoints=80)
    out = tmp_path / "out"
    first = subprocess.Popen(
        [sys.executable, "-m", "walker.cli", "run", world, "--controller", "s2c", "--paths", "10",
         "--slots", "1", "--workers", "2", "--out", str(out)],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(0.3)
    second = _cli("run", world, "--controller", "s2c", "--paths", "6", "--slots", "1",
                  "--workers", "1", "--out", str(out))
    _, err1 = first.communicate(timeout=300)
    kept: set[int] = set()
    for code, err, n in ((first.returncode, err1, 10), (second.returncode, second.stderr, 6)):
        if code == 0:
            kept |= set(range(n))
        else:  # it met the other one's lock: refused with one line, nothing written
            assert code == 2 and "another walker run is writing" in err, err
            assert len(err.strip().splitlines()) == 1
    assert kept, "both runs were refused"
    paths = sorted(int(r["path"]) for r in read_trials(out / "trials.csv"))
    assert paths == sorted(kept)


# --- 2. a kill while a torn line is repaired -----------------------------------------------------
def test_a_kill_while_repairing_a_torn_line_leaves_every_row(tmp_path, monkeypatch):
    world = _world(tmp_path)
    out = tmp_path / "out"
    run_study(_study(world, paths=3), out, workers=1)
    trials = out / "trials.csv"
    with open(trials, "a") as fh:
        fh.write("faults,s2c,mr2c,1,3,0")  # a row torn by a kill
    damaged = trials.read_bytes()

    def killed(path, write, **kw):  # the repair's data are written aside, then the process dies
        write(Path(path).with_name(".aside.tmp"))
        raise KeyboardInterrupt

    monkeypatch.setattr(R, "atomic_write", killed)  # trials.csv's writer repairs it
    with pytest.raises(KeyboardInterrupt):
        run_study(_study(world, paths=4), out, workers=1)
    assert trials.read_bytes() == damaged  # never truncated in place
    monkeypatch.undo()
    rows = run_study(_study(world, paths=4), out, workers=1)
    assert sorted(int(r["path"]) for r in rows) == [0, 1, 2, 3]


# --- 5. a full disk ------------------------------------------------------------------------------
def _enospc(*args, **kw):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_a_full_disk_while_writing_the_manifest_leaves_no_empty_manifest(tmp_path, monkeypatch):
    world = _world(tmp_path)
    out = tmp_path / "out"
    monkeypatch.setattr(Path, "write_text", _enospc)
    with pytest.raises(ConfigError, match="No space left on device"):
        run_study(_study(world), out, workers=1)
    monkeypatch.undo()
    assert not (out / E.MANIFEST_FILE).exists()
    assert len(run_study(_study(world), out, workers=1)) == 4  # space freed: the run works


def test_an_empty_manifest_left_by_an_older_walker_beside_no_trials_is_written_again(tmp_path):
    world = _world(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / E.MANIFEST_FILE).write_text("")
    assert len(run_study(_study(world), out, workers=1)) == 4


def test_a_full_disk_while_appending_rows_ends_in_one_line_and_resumes(tmp_path, monkeypatch):
    world = _world(tmp_path)
    out = tmp_path / "out"
    real = E._ResultsFile._sync
    calls = []

    def sync(self):
        calls.append(1)
        if len(calls) == 3:  # the header, the first task's rows, then the disk is full
            _enospc()
        real(self)

    monkeypatch.setattr(E._ResultsFile, "_sync", sync)
    with pytest.raises(ConfigError) as info:
        run_study(_study(world, paths=4), out, workers=1, slots=1)
    assert "No space left on device" in str(info.value) and "resumes" in str(info.value)
    assert "\n" not in str(info.value)
    monkeypatch.undo()
    rows = run_study(_study(world, paths=4), out, workers=1, slots=1)
    assert sorted(int(r["path"]) for r in rows) == [0, 1, 2, 3]
    assert len({r["path"] for r in rows}) == len(rows)  # no row twice


# --- 3. two worlds with the same file name -------------------------------------------------------
def test_two_worlds_with_one_file_name_are_refused_before_anything_runs(tmp_path):
    for d in ("x", "y"):
        (tmp_path / d).mkdir()
        (tmp_path / d / "world.yaml").write_text(WORLD.format(waypoints=4))
    out = tmp_path / "out"
    proc = _cli("compare", str(tmp_path / "x/world.yaml"), str(tmp_path / "y/world.yaml"),
                "--controllers", "s2c,none", "--paths", "2", "--out", str(out))
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"walker: error: {tmp_path / 'y/world.yaml'}: its trials would be labelled 'world' like "
        f"those of {tmp_path / 'x/world.yaml'} (trials.csv tells worlds apart by file name); "
        "rename one of the files"]
    assert not (out / "study.json").exists() and not (out / "trials.csv").exists()
    study = tmp_path / "s.yaml"
    study.write_text("schema: 1\nname: s\nworlds: [x/world.yaml, y/world.yaml]\n"
                     "controllers: [s2c]\npaths: 2\n")
    proc = _cli("experiment", str(study), "--out", str(out))
    assert proc.returncode == 2 and "rename one of the files" in proc.stderr
    (tmp_path / "y/world.yaml").rename(tmp_path / "y/other.yaml")
    proc = _cli("compare", str(tmp_path / "x/world.yaml"), str(tmp_path / "y/other.yaml"),
                "--controllers", "s2c,none", "--paths", "2", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert len(read_trials(out / "trials.csv")) == 8


# --- 14. an empty --out --------------------------------------------------------------------------
@pytest.mark.parametrize("command", [
    ["run", "{w}", "--controller", "s2c", "--paths", "1"],
    ["compare", "{w}", "--controllers", "s2c,none", "--paths", "1"],
    ["plot", "{w}", "--controller", "s2c"],
    ["render", "{w}", "--controller", "s2c"],
    ["plot-world", "{w}"],
])
def test_an_empty_out_is_refused(tmp_path, command):
    world = _world(tmp_path)
    args = [a.format(w=world) for a in command]
    for empty in ("", " "):
        proc = subprocess.run([sys.executable, "-m", "walker.cli", *args, "--out", empty],
                              cwd=tmp_path, capture_output=True, text=True, timeout=120,
                              env={**os.environ, "PYTHONPATH": str(REPO)})
        assert proc.returncode == 2, proc.stderr
        assert "empty path" in proc.stderr and "Traceback" not in proc.stderr
        assert sorted(p.name for p in tmp_path.iterdir()) == ["faults.yaml"]  # nothing written
    with pytest.raises(ConfigError, match="empty path"):
        run_study(_study(world), "", workers=1)


# --- 4. a file the world names changes between runs ----------------------------------------------
def test_resume_refuses_a_changed_file_the_world_names(tmp_path):
    (tmp_path / "t.csv").write_text("x,y\n" + "".join(f"{-2 + 0.05 * i:g},-2\n" for i in range(80)))
    world = tmp_path / "moving.yaml"
    world.write_text(
        "schema: 1\nname: moving\nphysical:\n  boundary: [[-3, -3], [3, -3], [3, 3], [-3, 3]]\n"
        "  moving_obstacles:\n    - {radius_m: 0.3, motion: trajectory, trajectory: t.csv}\n"
        "virtual:\n  boundary: [[-8, -8], [8, -8], [8, 8], [-8, 8]]\n"
        "path:\n  model: waypoints\n  waypoints: 4\n")
    out = tmp_path / "out"
    args = ("run", str(world), "--controller", "s2c", "--out", str(out))
    assert _cli(*args, "--paths", "2").returncode == 0
    (tmp_path / "t.csv").write_text("x,y\n" + "".join(f"{2 - 0.05 * i:g},2\n" for i in range(40)))
    proc = _cli(*args, "--paths", "4")
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"walker: error: {out}: holds results of a different study (differs in: worlds); "
        "use another --out folder"]
    assert len(read_trials(out / "trials.csv")) == 2  # nothing mixed in
    assert _cli(*args[:-1], str(tmp_path / "new"), "--paths", "4").returncode == 0


# --- 12. one line, not a traceback ---------------------------------------------------------------
def test_bad_schedulers_get_one_line(tmp_path):
    world = _world(tmp_path)
    for address, words in (("zzz", "expected a Dask scheduler address"),
                           ("tcp://127.0.0.1:1", "cannot reach the Dask scheduler")):
        proc = _cli("run", world, "--controller", "s2c", "--paths", "1", "--scheduler", address,
                    "--out", str(tmp_path / "out"))
        assert proc.returncode == 2 and words in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(("damage", "words"), [
    (lambda out: (out / "study.json").write_text("[1, 2]\n"), "not a study manifest (a JSON list"),
    (lambda out: (out / "study.json").write_bytes(b"\xff\n"), "unreadable study manifest"),
    (lambda out: open(out / "trials.csv", "ab").write(b"faults,s2c,mr2c,1,\xff\n"),
     "trials.csv:4: not a walker trials file (bytes that are not UTF-8 text)"),
    (lambda out: (out / "trials.csv").write_text(
        (out / "trials.csv").read_text().replace("faults,s2c,mr2c,1,1,", "faults,s2c,mr2c,X,1,")),
     "trials.csv:3: not a walker trials file (users 'X' is not a whole number)"),
])
def test_a_damaged_output_folder_gets_one_line(tmp_path, damage, words):
    world = _world(tmp_path)
    out = tmp_path / "out"
    assert _cli("run", world, "--controller", "s2c", "--paths", "2", "--out", str(out)).returncode == 0
    damage(out)
    proc = _cli("run", world, "--controller", "s2c", "--paths", "3", "--out", str(out))
    assert proc.returncode == 2, proc.stderr
    assert words in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr


# --- 13. walker import --out ---------------------------------------------------------------------
SQUARE = "-5.0,-5.0\n5.0,-5.0\n5.0,5.0\n-5.0,5.0\n"


def test_import_never_replaces_a_device_a_pipe_a_folder_or_its_input(tmp_path):
    space = tmp_path / "lab.txt"
    space.write_text(SQUARE)
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    (tmp_path / "folder").mkdir()
    for out, words in ((fifo, "is not a regular file"), (tmp_path / "folder", "is a folder"),
                       (space, "is the input file")):
        proc = _cli("import", "openrdw", str(space), "--out", str(out))
        assert proc.returncode == 2 and words in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1
    assert fifo.is_fifo() and (tmp_path / "folder").is_dir() and space.read_text() == SQUARE


def test_import_escapes_control_characters_in_names(tmp_path):
    from walker.files.worldfile import load_environment

    space = tmp_path / "odd\nname\x07.txt"
    space.write_text(SQUARE)
    out = tmp_path / "env.yaml"
    name = 'a"b\\c\x1b[31m\u2028d'
    proc = _cli("import", "openrdw", str(space), "--name", name, "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    assert all(c.isprintable() or c == "\n" for c in text) and text.count("\n") == 6
    assert len(load_environment(out).boundary) == 4  # walker reads it
    data = yaml.safe_load(text)
    assert data["name"] == name and data["description"].endswith(space.name)


# --- 11. a CSV of blank lines --------------------------------------------------------------------
def test_a_csv_of_blank_lines_is_read_in_little_memory(tmp_path):
    from walker.files.worldcheck import MAX_CSV_BYTES

    (tmp_path / "t.csv").write_bytes(b"5,5\n" + b"\n" * (MAX_CSV_BYTES - 16))
    world = tmp_path / "w.yaml"
    world.write_text(
        "schema: 1\nphysical:\n  boundary: [[0, 0], [10, 0], [10, 10], [0, 10]]\n"
        "  moving_obstacles:\n    - {radius_m: 0.5, motion: trajectory, trajectory: t.csv}\n"
        "virtual:\n  boundary: [[0, 0], [20, 0], [20, 20], [0, 20]]\n")
    small = tmp_path / "small.yaml"  # the same world with a one-row CSV: what validating costs
    (tmp_path / "s.csv").write_text("5,5\n")
    small.write_text(world.read_text().replace("t.csv", "s.csv"))
    # the validating process's own peaks, after the small world and after the big one: a peak
    # alone is not the process's (Linux carries the forking test worker's resident size over
    # exec into the child's ru_maxrss: 1 GB late in the suite), and RUSAGE_CHILDREN would hold
    # every earlier child's
    code = ("import resource, sys; from walker.cli import main; peak = lambda: print(resource."
            "getrusage(resource.RUSAGE_SELF).ru_maxrss); "
            f"rc = main(['validate', {str(small)!r}]); peak(); "
            f"rc += main(['validate', {str(world)!r}]); peak(); sys.exit(rc)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    small_kib, big_kib = (int(v) for v in proc.stdout.split() if v.isdigit())
    assert big_kib - small_kib < 500_000  # KiB: the 64 MiB file, not 7 GB of line objects


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(["\n", "\r", "\r\n", "\x0b", "\x0c", "\x85", "\u2028", " ", "\t",
                                 "#", "1", ",", "2.5", "x", "\x1c", "\ufeff"]), max_size=40))
def test_csv_lines_are_those_of_splitlines(tmp_path_factory, parts):
    """The streaming scan keeps exactly the rows (and line numbers) of str.splitlines."""
    from walker.files.worldcheck import _csv_lines

    text = "".join(parts)
    f = tmp_path_factory.mktemp("csv") / "a.csv"
    f.write_bytes(text.encode("utf-8"))
    decoded = text.encode("utf-8").decode("utf-8-sig")
    expected = [(n, s.strip()) for n, s in enumerate(decoded.splitlines(), 1)]
    assert _csv_lines(f) == [(n, s) for n, s in expected if s and not s.startswith("#")]


# --- 10. absurd numbers of paths -----------------------------------------------------------------
def test_an_absurd_number_of_paths_is_refused_at_once(tmp_path):
    from walker.defaults import MAX_PATHS

    world = _world(tmp_path)
    out = tmp_path / "out"
    proc = _cli("run", world, "--controller", "s2c", "--paths", "1000000000000", "--out", str(out))
    assert proc.returncode == 2 and f"expected at most {MAX_PATHS:,} paths" in proc.stderr
    study = tmp_path / "s.yaml"
    for value in ("1e9", "1000000000"):
        study.write_text(f"schema: 1\nname: s\nworlds: [faults.yaml]\ncontrollers: [s2c]\n"
                         f"paths: {value}\n")
        proc = _cli("experiment", str(study), "--out", str(out))
        assert proc.returncode == 2 and "s.yaml:5 paths: expected an integer in [1, 1e+06]" \
            in proc.stderr, proc.stderr
    with pytest.raises(ConfigError, match="expected 1 to 1,000,000 paths"):
        run_study(_study(world, paths=MAX_PATHS + 1), out, workers=1)
    assert not out.exists()


class _CountingDone(set):
    """A ``done`` set that counts its lookups."""

    def __init__(self) -> None:
        super().__init__()
        self.lookups = 0

    def __contains__(self, key):
        self.lookups += 1
        return super().__contains__(key)


def test_tasks_are_made_as_they_are_taken(tmp_path):
    """A million paths: the first task costs one task's lookups, not a pass over every path."""
    from walker.defaults import MAX_PATHS

    world = _world(tmp_path)
    study = Study(worlds=(world,), controllers=(ControllerSpec(name="s2c"),
                                                ControllerSpec(name="none")),
                  paths=MAX_PATHS, seed=0)
    bundles = E._bundles(study)
    done = _CountingDone()
    first = next(E._tasks(study, done, 16, bundles))
    assert first.paths == tuple(range(16)) and len(first.controllers) == 2
    assert done.lookups == 2 * 16


@settings(max_examples=40, deadline=None)
@given(paths=st.integers(1, 40), slots=st.integers(1, 9), users=st.integers(1, 2),
       done_bits=st.integers(0, 2 ** 160 - 1), split=st.booleans())
def test_tasks_cover_every_missing_trial_once(tmp_path_factory, paths, slots, users, done_bits,
                                              split):
    world = _world(tmp_path_factory.mktemp("w"))
    names = ("s2c", "none")
    study = Study(worlds=(world,), controllers=tuple(ControllerSpec(name=n) for n in names),
                  paths=paths, seed=0, users=(users,))
    keys = [("faults", c, users, p, u) for c in names for p in range(paths) for u in range(users)]
    done = {k for i, k in enumerate(keys) if done_bits >> i & 1}
    missing = {(c, p) for c in names for p in range(paths)  # a trial: every user's row
               if any(("faults", c, users, p, u) not in done for u in range(users))}
    got = [(c.label, p) for t in E._tasks(study, done, slots, E._bundles(study), split=split)
           for c in t.controllers for p in t.paths]
    assert sorted(got) == sorted(missing)  # every unfinished trial, once
    for t in E._tasks(study, done, slots, E._bundles(study), split=split):
        assert len(t.paths) <= slots and (not split or len(t.controllers) == 1)


# --- 8. what a worker loads ---------------------------------------------------------------------
_ABS_WORLD = "schema: 1\nname: absolute\n" + _ROOMS + "path: {{model: file, file: {csv}}}\n"


def test_a_worker_loads_the_bytes_the_study_hashed_not_its_own_disk(tmp_path):
    """The campaign's case: a world naming a CSV by absolute path, a different file there when
    the worker loads it (another machine's disk, or a file swapped after the hash check)."""
    from walker.files.bundle import bundle_world
    from walker.paths import generate_trial

    csv = tmp_path / "elsewhere" / "route.csv"
    csv.parent.mkdir()
    csv.write_text("x,y\n0,0\n5,5\n-5,5\n")
    (tmp_path / "w").mkdir()
    world = tmp_path / "w" / "absolute.yaml"
    world.write_text(_ABS_WORLD.format(csv=csv))
    bundle = bundle_world(world)
    hashed = _study(str(world)).manifest({str(world): bundle})["worlds"][0]["reads"]
    assert hashed == [{"file": "../elsewhere/route.csv",
                       "sha256": hashlib.sha256(csv.read_bytes()).hexdigest()}]
    before = generate_trial(E._load(bundle), 0, 0)
    loaded = walker.load_world(world)
    E._WORLDS.clear()
    csv.write_text("x,y\n0,0\n-5,-5\n")  # what the worker's disk holds
    again = generate_trial(E._load(bundle), 0, 0)
    assert again.entries.tobytes() == before.entries.tobytes()
    assert again.virtual_length_m == pytest.approx(before.virtual_length_m)
    # a world loaded before the file changed keeps walking what it read
    assert generate_trial(loaded, 0, 0).entries.tobytes() == before.entries.tobytes()
    assert again.entries.tobytes() != generate_trial(walker.load_world(world), 0, 0).entries.tobytes()


def test_the_submitting_process_reads_each_file_once(tmp_path, monkeypatch):
    """Hashed, checked and run from one read: nothing can be swapped in between."""
    csv = tmp_path / "route.csv"
    csv.write_text("x,y\n0,0\n5,5\n-5,5\n")
    world = tmp_path / "absolute.yaml"
    world.write_text(_ABS_WORLD.format(csv=csv))
    opened: list[str] = []
    real = os.open

    def counting(path, *a, **kw):
        opened.append(str(path))
        return real(path, *a, **kw)

    monkeypatch.setattr(os, "open", counting)
    run_study(_study(str(world), paths=2), tmp_path / "out", workers=1)
    assert opened.count(str(world)) == 1 and opened.count(str(csv)) == 1


def test_a_run_writes_nothing_to_the_temporary_folder(tmp_path, monkeypatch):
    """Workers used to unpack every world into a shared temporary folder (a read-only one ended
    a serial run with a traceback); they load the bytes the task carries."""
    import tempfile

    ro = tmp_path / "tmp"
    ro.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(ro))
    ro.chmod(0o500)
    try:
        rows = run_study(_study(_world(tmp_path), paths=2), tmp_path / "out", workers=1)
    finally:
        ro.chmod(0o700)
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert not list(ro.iterdir())


# --- 6. code a file names ------------------------------------------------------------------------
_PAYLOAD = """\
import pathlib
pathlib.Path(__file__).with_name("RAN").write_text("ran")
from walker.controllers import BaseController


class X(BaseController):
    name = "x"
    default_reset = "r2fd"
    PARAMS = {}

    def decide(self, obs):
        g = self.gains
        g.reset_identity()
        return g
"""
_ROOM = ("schema: 1\nphysical: {boundary: [[0, 0], [5, 0], [5, 5], [0, 5]]}\n"
         "virtual: {boundary: [[0, 0], [9, 0], [9, 9], [0, 9]]}\n")


def _payload(tmp_path: Path) -> dict:
    (tmp_path / "wpayload.py").write_text(_PAYLOAD)
    (tmp_path / "w.yaml").write_text(_ROOM + 'controllers: {"wpayload:X": {}}\n'
                                     'resets: {"wpayload:X": {a: 1}}\n')
    (tmp_path / "r.yaml").write_text(_ROOM + 'controllers: {s2c: {reset: "wpayload:X"}}\n')
    (tmp_path / "s.yaml").write_text('schema: 1\nworlds: [r.yaml]\npaths: 1\n'
                                     'controllers: [{name: "wpayload:X"}, {name: s2c, reset: "this:s"}]\n')
    return {**os.environ, "PYTHONPATH": str(tmp_path)}


def test_validate_imports_nothing_a_file_names(tmp_path):
    env = _payload(tmp_path)
    for name, names in (("w.yaml", "wpayload:X"), ("r.yaml", "wpayload:X"),
                        ("s.yaml", "wpayload:X, this:s")):
        proc = subprocess.run([sys.executable, "-m", "walker.cli", "validate", name],
                              cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.strip() == f"OK {name} (names code, not imported so not checked: {names})"
        assert "Zen" not in proc.stdout + proc.stderr and "Beautiful" not in proc.stdout
        assert not (tmp_path / "RAN").exists(), name
    walker.load_world(tmp_path / "w.yaml")  # nor does loading a world
    assert not (tmp_path / "RAN").exists()


def test_a_run_imports_only_what_it_uses_and_says_so_first(tmp_path):
    env = _payload(tmp_path)
    run = [sys.executable, "-m", "walker.cli", "run", "r.yaml", "--paths", "1"]
    proc = subprocess.run([*run, "--controller", "none", "--out", "o1"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and "note" not in proc.stderr, proc.stderr
    assert not (tmp_path / "RAN").exists()  # s2c's setting names the code; the run is 'none'
    proc = subprocess.run([*run, "--controller", "s2c", "--out", "o2"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    lines = proc.stderr.strip().splitlines()
    assert lines[0].startswith("walker: note: importing module 'wpayload' for reset policy "
                               "'wpayload:X': its code runs now"), proc.stderr
    assert (tmp_path / "RAN").exists()
    assert proc.returncode == 2 and lines[-1].endswith(
        "class wpayload.X is not a reset policy class (expected a walker.resets.ResetPolicy "
        "subclass)"), proc.stderr


def test_import_paths_can_be_refused_outright(tmp_path):
    env = {**_payload(tmp_path), "WALKER_IMPORT_PATHS": "refuse"}
    for cmd in (["validate", "s.yaml"], ["experiment", "s.yaml", "--out", "o"],
                ["run", "w.yaml", "--controller", "wpayload:X", "--paths", "1", "--out", "o2"]):
        proc = subprocess.run([sys.executable, "-m", "walker.cli", *cmd], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2, (cmd, proc.stderr)
        [line] = proc.stderr.strip().splitlines()
        assert "import paths are refused (WALKER_IMPORT_PATHS=refuse)" in line, line
    assert not (tmp_path / "RAN").exists()


# --- 7. nothing quoted from a file that is not what it was named as ------------------------------
_SECRET = "S3CRETHASH"
_SECRET_FILES = {
    "shadow": f"root:$6$rounds=5000$salt${_SECRET}:19000:0:99999:7:::\ndaemon:*:19000::::::\n",
    "passwd": f"root:x:0:0:{_SECRET}:/root:/bin/bash\nbin:x:1:1::/bin:/sbin/nologin\n",
    "status": f"Name:\tpython3\nUmask:\t0022\nState:\tS ({_SECRET})\n",
    "env": f"API_KEY={_SECRET}\nOTHER=1\n",
    "json": f'{{"password": "{_SECRET}", "user": "root"}}\n',
    "csv": f"user,password\nroot,{_SECRET}\n",
    "key": f"-----BEGIN OPENSSH PRIVATE KEY-----\n{_SECRET}AAAA\n-----END OPENSSH PRIVATE KEY-----\n",
}


def _routes(tmp_path: Path, secret: Path) -> dict[str, list[str]]:
    box = "boundary: [[0, 0], [9, 0], [9, 9], [0, 9]]"
    head = f"schema: 1\nphysical: {{{box}}}\nvirtual: {{{box}}}\n"
    files = {
        "include.yaml": f"schema: 1\nphysical: {{include: {secret}}}\nvirtual: {{{box}}}\n",
        "file.yaml": head + f"path: {{model: file, file: {secret}}}\n",
        "replay.yaml": head + f"path: {{model: replay, file: {secret}}}\n",
        "trajectory.yaml": f"schema: 1\nphysical: {{{box}}}\nvirtual:\n  {box}\n"
                           f"  moving_obstacles: [{{radius_m: 0.3, trajectory: {secret}}}]\n",
        "study.yaml": f"schema: 1\nworlds: [{secret}]\ncontrollers: [s2c]\n",
    }
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    return {"world": ["validate", str(secret)],
            **{name: ["validate", str(tmp_path / name)] for name in files},
            "experiment": ["experiment", str(tmp_path / "study.yaml"), "--out", str(tmp_path / "o")],
            "pasumi": ["import", "pasumi", str(secret)],
            "pasumi-obstacles": ["import", "pasumi", str(tmp_path / "ok.txt"), str(secret)],
            "openrdw": ["import", "openrdw", str(secret)]}


@pytest.mark.parametrize("kind", sorted(_SECRET_FILES))
def test_no_line_of_a_file_named_by_mistake_is_shown(tmp_path, capsys, kind):
    from walker.cli import main  # in this process: the command line's own entry point

    secret = tmp_path / f"secret-{kind}"
    secret.write_text(_SECRET_FILES[kind])
    (tmp_path / "ok.txt").write_text("0,0\n5,0\n5,5\n0,5\n")
    for route, args in _routes(tmp_path, secret).items():
        code = main(args)
        out, err = capsys.readouterr()
        assert code == 2, (route, out, err)
        assert _SECRET not in err + out, (route, err)
        assert len(err.strip().splitlines()) == 1, (route, err)


def test_a_file_of_the_right_kind_still_shows_its_bad_line(tmp_path):
    (tmp_path / "route.csv").write_text("x,y\n1,1\n2,2\nthree,3\n")
    (tmp_path / "w.yaml").write_text(
        "schema: 1\nphysical: {boundary: [[0, 0], [9, 0], [9, 9], [0, 9]]}\n"
        "virtual: {boundary: [[0, 0], [9, 0], [9, 9], [0, 9]]}\n"
        "path: {model: file, file: route.csv}\n")
    proc = _cli("validate", str(tmp_path / "w.yaml"))
    assert "row 4: expected 'x,y' (two finite numbers within ±1e+06 m), got 'three,3'" in proc.stderr
    (tmp_path / "v.yaml").write_text("scheme: 1\n")
    proc = _cli("validate", str(tmp_path / "v.yaml"))
    assert "unknown key 'scheme' (did you mean 'schema'?)" in proc.stderr
    (tmp_path / "u.yaml").write_text("schema: 1\ncolour: blue\n")
    assert "unknown key 'colour'" in _cli("validate", str(tmp_path / "u.yaml")).stderr


# --- 12 (part). a recorded walk of absurd times ---------------------------------------------------
@pytest.mark.parametrize("rows, message", [
    ("0,0,0\n1,0,1e308\n", "row 3: expected 'x,y,t' (three finite numbers, positions within "
                           "±1e+06 m, time within ±1e+09 s), got '1,0,1e308'"),
    ("0,0,0\n0.5,0,1\n1,0,-1e308\n", "row 4: expected 'x,y,t'"),
    ("0,0,-1e9\n1,0,1e9\n", "lasts 2e+09 s: 40000000000 frames of 0.05 s; expected at most"),
])
def test_a_replay_with_absurd_times_gets_one_line_and_no_warning(tmp_path, rows, message):
    (tmp_path / "walk.csv").write_text("x,y,t\n" + rows)
    (tmp_path / "rw.yaml").write_text(_ROOM.replace("[0, 0], [9, 0], [9, 9], [0, 9]",
                                                    "[-9, -9], [9, -9], [9, 9], [-9, 9]")
                                      + "path: {model: replay, file: walk.csv}\n")
    proc = subprocess.run([sys.executable, "-W", "error", "-m", "walker.cli", "validate",
                           str(tmp_path / "rw.yaml")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    [line] = proc.stderr.strip().splitlines()
    assert message in line, line


# --- 12 (part). walker import --out on a read-only file system ------------------------------------
def test_import_onto_a_read_only_file_system_gets_one_line(tmp_path, monkeypatch, capsys):
    """The write fails and so does the cleanup of its temporary file: one line, no traceback."""
    from walker.cli import main

    (tmp_path / "room.txt").write_text("0,0\n5,0\n5,5\n0,5\n")
    real_unlink = Path.unlink

    def read_only(self, *a, **kw):
        if self.name.endswith(".tmp.yaml"):
            raise OSError(errno.EROFS, "Read-only file system")
        return real_unlink(self, *a, **kw)

    def no_write(self, *a, **kw):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(Path, "unlink", read_only)
    monkeypatch.setattr(Path, "write_text", no_write)
    out = tmp_path / "room.yaml"
    assert main(["import", "pasumi", str(tmp_path / "room.txt"), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Read-only file system" in err[0], err
    assert not out.exists()
