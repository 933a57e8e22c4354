"""Every route gives the same trials: the command line as a user types it, the Python API, worker
processes, a Dask cluster, resumed runs and study files, option by option.

The matrix reads the run commands' options from the parser: an option that is neither in
:data:`RUN_CASES` nor in :data:`NOT_TRIAL_OPTIONS` (with the reason it cannot change a trial)
fails :func:`test_every_run_option_is_in_the_matrix`, so a new option cannot skip it.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

import walker
from walker.cli import build_parser, main
from walker.simulation.sim import RESULT_FIELDS

COMPARED = [f for f in RESULT_FIELDS if f != "wall_time_s"]

# A small cluttered room with the authors' rules (so --hull-check changes them), short paths.
WORLD = """\
schema: 1
name: routes
physical:
  boundary: [[-3.5, -3.5], [3.5, -3.5], [3.5, 3.5], [-3.5, 3.5]]
  obstacles:
    - [[0.5, 0.5], [2, 0.5], [2, 2], [0.5, 2]]
virtual:
  boundary: [[-6, -6], [6, -6], [6, 6], [-6, 6]]
  obstacles:
    - [[-4, -4], [-2, -4], [-2, -2], [-4, -2]]
    - [[2, 1], [4, 1], [4, 3], [2, 3]]
path: {model: waypoints, waypoints: 6}
simulation: {contact: centre, facing_normal: line, reset_escape: false, moving_pause: authors}
resets:
  mr2c: {center: origin, normal: origin_line}
"""

PATHS, SEED = 3, 5

RUN_CASES: dict[str, list[tuple[list[str], dict]]] = {
    # option: [(extra command-line arguments, the same as simulate() keywords), ...]
    "--controller": [(["--controller", "vispoly"], {"controller": "vispoly"}),
                     (["--controller", "arc", "--param", "memory=run"],
                      {"controller": "arc", "params": {"memory": "run"}})],
    "--param": [(["--param", "bisector=angular"], {"params": {"bisector": "angular"}})],
    "--reset": [(["--reset", "two_one"], {"reset": "two_one"})],
    "--reset-param": [(["--controller", "s2c", "--reset-param", "normal=edge_side"],
                       {"controller": "s2c", "reset_params": {"normal": "edge_side"}})],
    "--paths": [(["--paths", "2"], {"paths": 2})],
    "--seed": [(["--seed", "11"], {"seed": 11})],
    "--users": [(["--users", "2"], {"users": 2})],
    "--hull-check": [(["--hull-check"], {"hull_check": True}),
                     (["--controller", "s2c", "--hull-check"],
                      {"controller": "s2c", "hull_check": True})],
    "--authors-antiparallel": [(["--authors-antiparallel"], {"antiparallel_fix": False})],
    "--rng": [(["--rng", "c_rand"], {"rng": "c_rand"}),
              (["--controller", "s2c", "--rng", "c_rand"], {"controller": "s2c", "rng": "c_rand"})],
    "--arithmetic": [(["--arithmetic", "authors"], {"arithmetic": "authors"}),
                     (["--controller", "arc", "--rng", "c_rand", "--arithmetic", "authors",
                       "--param", "memory=run"],
                      {"controller": "arc", "rng": "c_rand", "arithmetic": "authors",
                       "params": {"memory": "run"}})],
    "--slots": [(["--slots", "1"], {}), (["--slots", "2", "--users", "2"], {"users": 2})],
    "--workers": [(["--workers", "2", "--slots", "1"], {}),
                  (["--workers", "2", "--slots", "1", "--rng", "c_rand", "--arithmetic",
                    "authors"], {"rng": "c_rand", "arithmetic": "authors"})],
    "--trace": [(["--trace"], {})],
}
"""Run options and the cases that test them (the base: vispoly, 3 paths, seed 5, one worker)."""

NOT_TRIAL_OPTIONS = {
    "--help": "prints help",
    "--out": "where the results go (every case writes its own folder)",
    "--scheduler": "the route itself: test_a_dask_cluster_gives_the_api_trials",
    "--tls-ca-file": "how the scheduler is reached: test_cluster.py's TLS cluster gives the "
                     "serial trials", "--tls-cert": "as --tls-ca-file", "--tls-key": "as --tls-ca-file",
    "--metric": "what the report tests, not the trials",
    "--controllers": "compare's list: test_compare_equals_the_api",
    "--experiments": "which bundled worlds (paper)",
    "--path": "which trial a picture shows: test_pictures_walk_the_api_trial",
    "--user": "whose virtual world a picture shows",
    "--start-frame": "picture framing", "--frames": "picture framing",
    "--stride": "picture framing", "--fps": "picture framing", "--size": "picture framing",
    "--dpi": "picture resolution",
}


@pytest.fixture(scope="module")
def world_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("routes") / "routes.yaml"
    path.write_text(WORLD)
    return path


def _cell(value) -> str:
    return repr(float(value)) if isinstance(value, float) else str(value)


def _api_rows(world_file: Path, **kw) -> list[dict[str, str]]:
    kw = {"paths": PATHS, "seed": SEED, "controller": "vispoly", **kw}
    results = walker.simulate(str(world_file), **kw)
    return [{f: _cell(r.row()[f]) for f in COMPARED} for r in results]


def _csv_rows(out: Path) -> list[dict[str, str]]:
    with open(out / "trials.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    rows.sort(key=lambda r: (int(r["path"]), int(r["user"])))
    return [{f: r[f] for f in COMPARED} for r in rows]


def _cli(world_file: Path, out: Path, extra: list[str]) -> int:
    args = ["run", str(world_file), "--controller", "vispoly", "--paths", str(PATHS), "--seed",
            str(SEED), "--workers", "1", "--out", str(out), *extra]
    return main(args)


def _same(cli_rows, api_rows) -> None:
    assert len(cli_rows) == len(api_rows)
    for c, a in zip(cli_rows, api_rows, strict=True):
        diff = {f: (c[f], a[f]) for f in COMPARED if c[f] != a[f]
                and not (_nan(c[f]) and _nan(a[f]))}
        assert not diff, f"path {c['path']} user {c['user']}: command line vs API {diff}"


def _nan(text: str) -> bool:
    try:
        return math.isnan(float(text))
    except ValueError:
        return False


def _run_options() -> set[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a.choices, dict))
    names = set()
    for command in ("run", "compare", "paper", "experiment", "render", "plot"):
        for action in sub.choices[command]._actions:
            names.update(o for o in action.option_strings if o.startswith("--"))
    return names


def test_every_run_option_is_in_the_matrix():
    missing = _run_options() - set(RUN_CASES) - set(NOT_TRIAL_OPTIONS)
    assert not missing, (f"options {sorted(missing)} are in no route test: add them to "
                         "RUN_CASES (or say in NOT_TRIAL_OPTIONS why they change no trial)")


def test_switches_by_name_and_as_sim_options_give_the_same_trials(world_file):
    """simulate()'s switches are SimOptions' fields: by name, as one ``options``, or both (a
    name replaces its field)."""
    from walker.simulation.sim import SimOptions

    kw = {"hull_check": True, "antiparallel_fix": False, "rng": "c_rand"}
    want = _api_rows(world_file, **kw)
    assert _api_rows(world_file, options=SimOptions(**kw)) == want
    assert _api_rows(world_file, options=SimOptions(hull_check=True, rng="numpy"),
                     antiparallel_fix=False, rng="c_rand") == want


def test_an_unknown_switch_is_a_type_error_naming_the_closest_keyword(world_file):
    with pytest.raises(TypeError, match=r"^simulate\(\) got an unexpected keyword argument "
                       r"'hul_check'\. Did you mean 'hull_check'\?$"):
        walker.simulate(str(world_file), hul_check=True)
    with pytest.raises(TypeError, match=r"'seeds'\. Did you mean 'seed'\?$"):
        walker.simulate(str(world_file), seeds=3)
    with pytest.raises(TypeError, match=r"'zzz' \(the switches are SimOptions' fields: .*trace"):
        walker.simulate(str(world_file), zzz=1)
    with pytest.raises(TypeError, match="expected a SimOptions, got dict"):
        walker.simulate(str(world_file), options={"trace": True})


CASES = [(opt, i, extra, kw) for opt, cases in RUN_CASES.items()
         for i, (extra, kw) in enumerate(cases)]


@pytest.mark.parametrize(("option", "i", "extra", "kw"), CASES,
                         ids=[f"{o}-{i}" for o, i, _, _ in CASES])
def test_command_line_equals_api(world_file, tmp_path, capsys, option, i, extra, kw):
    assert _cli(world_file, tmp_path / "out", extra) == 0, capsys.readouterr().err
    _same(_csv_rows(tmp_path / "out"), _api_rows(world_file, **kw))


@pytest.mark.parametrize("extra", [[], ["--rng", "c_rand"],
                                   ["--controller", "arc", "--param", "memory=run",
                                    "--rng", "c_rand", "--arithmetic", "authors"]],
                         ids=["numpy", "c_rand", "arc-memory-run"])
def test_a_resumed_run_equals_the_api(world_file, tmp_path, capsys, extra):
    """A run that lost its last trials (a kill) and is started again gives the API's trials:
    the missing paths are walked alone, on the stream and chain of the whole run."""
    out = tmp_path / "out"
    assert _cli(world_file, out, extra) == 0
    lines = (out / "trials.csv").read_text().splitlines(keepends=True)
    (out / "trials.csv").write_text("".join(lines[:2]))  # header and the first trial only
    assert _cli(world_file, out, extra) == 0
    kw = {}
    for flag, key in (("--rng", "rng"), ("--arithmetic", "arithmetic"),
                      ("--controller", "controller")):
        if flag in extra:
            kw[key] = extra[extra.index(flag) + 1]
    if "--param" in extra:
        kw["params"] = {"memory": "run"}
    _same(_csv_rows(out), _api_rows(world_file, **kw))


def test_a_study_file_with_a_sweep_equals_the_api(world_file, tmp_path, capsys):
    from walker.files.variants import apply_variant
    from walker.files.worldfile import load_world

    study = tmp_path / "study.yaml"
    study.write_text(f"schema: 1\nworlds: [{world_file}]\ncontrollers: [vispoly, {{name: s2c, "
                     "reset: r2c}]\npaths: 2\nseed: 5\nrng: c_rand\narithmetic: authors\n"
                     "hull_check: true\nsweep: {room_size_m: [6, 8]}\n")
    out = tmp_path / "out"
    assert main(["experiment", str(study), "--out", str(out), "--workers", "2",
                 "--slots", "1"]) == 0
    with open(out / "trials.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    base = load_world(world_file)
    for size in (6, 8):
        world = apply_variant(base, (("room_size_m", size),))
        for label, kw in (("vispoly", {"controller": "vispoly"}),
                          ("s2c[reset=r2c]", {"controller": "s2c", "reset": "r2c"})):
            got = [{f: r[f] for f in COMPARED} for r in rows
                   if r["world"] == world.label and r["controller"] == label]
            want = walker.simulate(world, paths=2, seed=5, rng="c_rand", arithmetic="authors",
                                   hull_check=True, **kw)
            want = [{f: _cell(x.row()[f]) for f in COMPARED} for x in want]
            for w in want:
                w["controller"] = label
            assert got, f"no rows for {world.label} {label}"
            _same(got, want)


def test_compare_equals_the_api(world_file, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["compare", str(world_file), "--controllers", "vispoly,s2c,arc", "--param",
                 "arc.memory=run", "--paths", str(PATHS), "--seed", str(SEED), "--rng", "c_rand",
                 "--workers", "2", "--slots", "2", "--out", str(out)]) == 0
    with open(out / "trials.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    for label, kw in (("vispoly", {}), ("s2c", {"controller": "s2c"}),
                      ("arc[memory=run]", {"controller": "arc", "params": {"memory": "run"}})):
        got = [{f: r[f] for f in COMPARED} for r in rows if r["controller"] == label]
        _same(got, _api_rows(world_file, rng="c_rand", **kw))


def test_a_dask_cluster_gives_the_api_trials(world_file, tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        code = _cli(world_file, tmp_path / "out",
                    ["--scheduler", cluster.scheduler_address, "--rng", "c_rand",
                     "--arithmetic", "authors", "--hull-check", "--slots", "1"])
    assert code == 0
    _same(_csv_rows(tmp_path / "out"),
          _api_rows(world_file, rng="c_rand", arithmetic="authors", hull_check=True))


def test_pictures_walk_the_api_trial(world_file, tmp_path, capsys):
    """``walker plot`` walks the trial ``walker run`` and the API walk, options and all."""
    out = tmp_path / "walk.png"
    assert main(["plot", str(world_file), "--controller", "vispoly", "--path", "2", "--seed",
                 str(SEED), "--rng", "c_rand", "--arithmetic", "authors", "--out",
                 str(out)]) == 0
    printed = capsys.readouterr().out
    [r] = walker.simulate(str(world_file), "vispoly", paths=[2], seed=SEED, rng="c_rand",
                          arithmetic="authors")
    assert f"{r.resets} resets, {r.virtual_distance_m:.1f} m virtual, {r.frames} frames" in printed


def test_the_readmes_authors_command_gives_their_totals(tmp_path, capsys, monkeypatch):
    """The README's "authors' own paths" command, typed as it stands there, prints the totals of
    the authors' simulator on those paths: ARC 1474 resets, Vis-Poly 1248."""
    import shlex

    repo = Path(__file__).resolve().parents[1]
    monkeypatch.chdir(repo)  # the command names worlds/exp1.yaml, as typed in a clone
    readme = (repo / "README.md").read_text(encoding="utf-8")
    [command] = [c for c in readme.replace("\\\n", " ").splitlines()
                 if c.startswith("walker compare") and "--rng c_rand" in c
                 and "--arithmetic authors" in c]
    argv = shlex.split(command)
    argv[argv.index("--out") + 1] = str(tmp_path / "authors")
    assert main(argv[1:]) == 0
    printed = capsys.readouterr().out
    assert "total arc[memory=run] 1474, vispoly 1248;" in printed, printed
