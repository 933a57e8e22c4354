"""walker: simulate redirected walking in virtual reality.

Run controllers on the worlds you draw, compare them with robust statistics, reproduce the
paper's experiments, picture a walk. Every command checks its input first: a bad world file,
an unknown controller or parameter, a bad number or an unwritable folder is one line
``walker: error: ...`` and exit status 2, never a traceback. Runs end with a count of their trials
by status and exit 1 if any trial did not finish ok. Ctrl-C keeps every finished trial (exit 130):
the same command resumes.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path

from walker.cli.args import (
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_TRIALS_FAILED,
    EXIT_USAGE,
    _edge_counts,
    _out_path,
    _Parser,
    _paths,
    _positive_int,
    _seed,
    _users,
    _world_file,
    add_execution_options,
    add_stream_options,
    add_trial_options,
    check_streams,
    check_world_settings,
    cluster_security,
    controller_specs,
    progress_bar,
    sim_options,
)
from walker.defaults import AUTHORS_SEED, DEFAULT_SEED
from walker.errors import ConfigError, WalkerError

__all__ = ["main", "build_parser"]

_DESCRIPTION = ("Simulate redirected walking in virtual reality: run redirection controllers on "
                "the rooms you draw, compare them with robust statistics, reproduce the paper's "
                "experiments, picture a walk.")
_EPILOG = ("Start with 'walker run WORLD.yaml --controller vispoly --paths 3 --out runs/demo'; "
           "'walker list' shows the controllers, reset policies and path models; "
           "'walker COMMAND --help' the options of a command. Documentation: docs/ in the "
           "repository.")


_REPORT = "report.md, stats.json and boxplots (PNG)"
"""What the commands that compare controllers add to an output folder."""


def _add_metric_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--metric", action="append", default=[], metavar="NAME",
                   help="also test this trials.csv column (repeatable), e.g. "
                        "injected_rotation_deg or mean_distance_to_wall_m (docs/model.md#metrics); "
                        "resets and resets per metre are always tested")


def build_parser() -> argparse.ArgumentParser:
    """The ``walker`` argument parser (one subcommand per task)."""
    from walker import __version__
    from walker.cli import live, pictures

    parser = _Parser(prog="walker", description=_DESCRIPTION, epilog=_EPILOG)
    parser.add_argument("--version", action="version", version=f"walker {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser,
                                metavar="COMMAND")

    p = sub.add_parser("run", help="simulate paths of one world with one controller",
                       description="Simulate paths 0..N-1 of WORLD with one controller; every "
                       "finished trial is appended to OUT/trials.csv at once (resumable), and "
                       "OUT/study.json says what the study is. No report: 'walker compare' "
                       "writes one.")
    p._sub = "run"
    p.add_argument("world", type=_world_file, metavar="WORLD", help="world file (YAML)")
    add_trial_options(p, multi=False, one_path=False)
    add_execution_options(p)
    p.add_argument("--trace", action="store_true",
                   help="also write a per-frame CSV of every path to OUT/traces/")

    p = sub.add_parser("compare", help="the same paths with several controllers, with robust "
                       "statistics", description="Run several controllers on the same paths of "
                       "one or more worlds and test the differences: 20 % trimmed means, WRS2's "
                       "robust repeated-measures ANOVA and pairwise contrasts (report.md, "
                       "stats.json, boxplots).")
    p._sub = "compare"
    p.add_argument("worlds", nargs="+", type=_world_file, metavar="WORLD", help="world file(s)")
    add_trial_options(p, multi=True, one_path=False)
    add_execution_options(p, writes=_REPORT)
    _add_metric_option(p)

    p = sub.add_parser("paper", help="reproduce the paper's four experiments",
                       description="Run Vis-Poly, ARC, APF and S2C on the paper's four "
                       "experiments (bundled worlds exp1..exp4, the authors' rules) and put "
                       "walker's Table 1 and medians next to the published values (paper.md).")
    p._sub = "paper"
    p.add_argument("--paths", type=_paths, default=100, metavar="N",
                   help="paths per experiment (default: %(default)s, as in the paper)")
    p.add_argument("--seed", type=_seed, default=None,
                   help=f"run seed (default: {DEFAULT_SEED}; with --rng c_rand {AUTHORS_SEED}, "
                        "the authors' srand seed)")
    add_execution_options(p, writes="paper.md, " + _REPORT)
    p.add_argument("--experiments", default="exp1,exp2,exp3,exp4", metavar="LIST",
                   help="comma-separated subset of exp1,exp2,exp3,exp4 (default: all)")
    p.add_argument("--hull-check", action="store_true",
                   help="walker's whole-body rules instead of the authors' centre-only check")
    add_stream_options(p)
    p.epilog = ("--rng c_rand draws the paths of Experiments 1-3 from the authors' C rand() "
                "stream; Experiment 4's ORCA paths have no such stream and stay numpy's.")

    p = sub.add_parser("experiment", help="run a study file (worlds × controllers × paths)",
                       description="Run the study a study file describes (its format: "
                       "walker/files/studyfile.py) and "
                       "write its report.")
    p._sub = "experiment"
    p.add_argument("study", type=_world_file, metavar="STUDY", help="study file (YAML)")
    p.add_argument("--paths", type=_paths, default=None, metavar="N",
                   help="paths per world and sweep point (default: the study file's 'paths')")
    p.add_argument("--seed", type=_seed, default=None,
                   help="run seed (default: the study file's 'seed')")
    add_execution_options(p, writes=_REPORT)
    _add_metric_option(p)

    p = sub.add_parser("validate", help="check world files (or every .yaml in a folder)",
                       description="Check world and study files: 'OK FILE', or one line naming "
                       "the file, the line, the key and the reason (exit 2).")
    p._sub = "validate"
    p.add_argument("worlds", nargs="+", metavar="FILE_OR_DIR",
                   help="world or study files, or folders of them (every *.yaml inside)")

    p = sub.add_parser("list", help="controllers, reset policies and path models with their "
                       "parameters", description="List every controller, reset policy and path "
                       "model (bundled and from installed plugins) with its parameters, "
                       "defaults and citations.")
    p._sub = "list"
    p.add_argument("kind", nargs="?", choices=("controllers", "resets", "paths"),
                   help="list only these")
    p.add_argument("--brief", action="store_true", help="names and one-line descriptions only")

    p = sub.add_parser("bench", help="speed: frames/s, µs per visibility query, memory",
                       description="Measure frames/s per controller, µs per visibility polygon, "
                       "memory growth over many paths, the time of 'walker paper' and "
                       "user-frames/s with several users in the Exp 2 room.")
    p._sub = "bench"
    p.add_argument("--paths", type=_paths, default=16, metavar="N",
                   help="paths of each frames/s run (default: %(default)s)")
    p.add_argument("--slots", type=_positive_int, default=16, metavar="K",
                   help="trials in lockstep in the frames/s runs (default: %(default)s; 1 "
                        "measures one trial alone)")
    p.add_argument("--repeats", type=_positive_int, default=3, metavar="R",
                   help="repetitions of each timing; the median is reported (default: "
                        "%(default)s)")
    p.add_argument("--controllers", default=None, metavar="A,B,...",
                   help="comma-separated (default: every bundled controller; vispoly,arc in "
                        "the users rows)")
    p.add_argument("--trial-paths", type=_positive_int, default=4, metavar="N",
                   help="paths of each one-trial-alone run (one slot; default: %(default)s)")
    p.add_argument("--memory-paths", type=_positive_int, default=1000, metavar="N",
                   help="paths of the memory-growth run (default: %(default)s)")
    p.add_argument("--paper-paths", type=int, default=10, metavar="N",
                   help="paths of the timed 'walker paper' run; 0 skips it (default: "
                        "%(default)s; the paper uses 100)")
    p.add_argument("--rows", type=_bench_rows, default=None, metavar="GROUP,...",
                   help="run only these groups of rows: frames, trial, visibility, memory, "
                        "paper, users, scaling, live (default: all)")
    p.add_argument("--users", type=_users, default=(1, 2, 4, 8), metavar="N,N,...",
                   help="numbers of users of the user-frames/s rows (default: 1,2,4,8)")
    p.add_argument("--waypoints", type=_positive_int, default=None, metavar="N",
                   help="waypoints per path in the user-frames/s and scaling frames/s rows "
                        "(default: the world's, 100)")
    p.add_argument("--edges", type=_edge_counts, default=None, metavar="N,N,...",
                   help="static edges of the generated worlds of the scaling rows' queries "
                        "(default: 20,200,2000,10000,20000)")
    p.add_argument("--frames-edges", type=_edge_counts, default=None, metavar="N,N,...",
                   help="static edges of the generated virtual city blocks of the scaling "
                        "rows' Vis-Poly frames/s (default: 200,2000,10000,20000)")
    p.add_argument("--queries", type=_positive_int, default=2000, metavar="N",
                   help="random observers per world of the scaling rows (default: %(default)s)")
    p.add_argument("--live-users", type=_users, default=(1, 4, 8), metavar="N,N,...",
                   help="numbers of users of the live rows (default: 1,4,8)")
    p.add_argument("--live-seconds", type=_positive_int, default=10, metavar="S",
                   help="seconds each live row streams poses at 90 Hz (default: %(default)s)")
    p.add_argument("--plot", default=None, metavar="PNG",
                   help="write the scaling rows' figure (µs per query and frames/s against "
                        "the edge count) to this file")

    p = sub.add_parser("import", help="an environment file from the authors' or OpenRDW's "
                       "text format", description="Write a schema-1 environment file "
                       "(docs/world-format.md#environment-files) from the authors' C++ "
                       "environment files (pasumi BOUNDARY.txt [OBSTACLES.txt]) or OpenRDW's "
                       "tracking-space file (openrdw SPACE.txt); a world includes it with "
                       "'physical: {include: FILE}'.")
    p._sub = "import"
    p.add_argument("format", choices=("pasumi", "openrdw"),
                   help="pasumi: a boundary file and an optional obstacle file ('//' ends an "
                        "obstacle); openrdw: one file, the boundary block then one "
                        "blank-line-separated block per obstacle")
    p.add_argument("files", nargs="+", metavar="FILE", help="the input file(s)")
    p.add_argument("--out", type=_out_path, default=None, metavar="FILE",
                   help="the environment file to write (default: standard output)")
    p.add_argument("--name", default=None, help="its name (default: the output file's stem, or "
                   "the first input's)")

    pictures.add_parsers(sub)
    live.add_parsers(sub)
    return parser


def _bench_rows(text: str) -> tuple[str, ...]:
    from walker.analysis.bench import ROWS

    groups = tuple(g.strip() for g in text.split(",") if g.strip())
    bad = [g for g in groups if g not in ROWS]
    if not groups or bad:
        raise argparse.ArgumentTypeError(f"expected some of {','.join(ROWS)}, got {text!r}")
    return groups


# --- commands ----------------------------------------------------------------------------------
def _cmd_run(args) -> int:
    from walker.files.worldfile import load_world
    from walker.simulation.experiment import Study, run_study, summary

    world = load_world(args.world)
    check_world_settings(world)
    check_streams([world], args.rng, args.seed)
    [spec] = controller_specs([args.controller], args.param, args.reset, args.reset_param)
    options = sim_options(args, trace=args.trace)
    study = Study(worlds=(args.world,), controllers=(spec,), paths=args.paths, seed=args.seed,
                  options=options, users=args.users or ())
    out = Path(args.out)
    on_results = None
    if args.trace:
        from walker.files.trace import write_trace

        def on_results(batch):
            for r in batch:
                write_trace(out / "traces", r)

    rows = run_study(study, out, workers=args.workers, scheduler=args.scheduler,
                     security=cluster_security(args), slots=args.slots,
                     progress=progress_bar(f"{world.label} {spec.label}"),
                     on_results=on_results)
    _note_held_paths(rows, study, out)
    for key, s in summary(rows).items():
        vd = [float(r["virtual_distance_m"]) for r in rows if r["status"] == "ok"]
        coll = [float(r["collisions"]) for r in rows if r["status"] == "ok"]
        print(f"{key}: {s['n']} paths ok, resets mean {s['mean']:.1f}, median "
              f"{s['median']:.1f}, virtual {sum(vd) / max(len(vd), 1):.1f} m/path, collisions "
              f"{sum(coll) / max(len(coll), 1):.2f}/path -> {out / 'trials.csv'}")
    return _final_status(rows)


ERRORS_SHOWN = 10
"""Most distinct trial errors printed at the end of a run (the rest are in trials.csv)."""


def _report_errors(rows) -> None:
    """One line on stderr per distinct error of the trials that raised: the first such trial,
    the exception and where it was raised, and how many trials share it."""
    from walker.simulation.experiment import crash_summary

    errors: dict[str, list[dict[str, str]]] = {}
    for r in rows:
        what = crash_summary(r["status"])
        if what is not None:
            errors.setdefault(what, []).append(r)
    for what, failed in list(errors.items())[:ERRORS_SHOWN]:
        r = failed[0]
        user = f" user {r['user']}" if int(r.get("users") or 1) > 1 else ""
        n = len(failed) - 1
        more = f" (and {n} more trial{'s' if n > 1 else ''})" if n else ""
        print(f"walker: error in trial {r['world']} {r['controller']} path {r['path']}{user}"
              f"{more}: {what}", file=sys.stderr)
    if len(errors) > ERRORS_SHOWN:
        print(f"walker: {len(errors) - ERRORS_SHOWN} more distinct errors: see the status column "
              "of trials.csv", file=sys.stderr)


def _note_held_paths(rows, study, out: Path) -> None:
    """Say so when the folder held more paths of the study than were asked for: every command
    reports all the rows of its folder's trials.csv."""
    per_world: dict[str, set[str]] = {}
    for r in rows:
        per_world.setdefault(r["world"], set()).add(r["path"])
    held = max((len(p) for p in per_world.values()), default=0)
    if held > study.paths:
        print(f"walker: note: {out} already held {held} paths per world of this study: the "
              f"results below cover all {held}, not the {study.paths} asked for (a new --out "
              f"folder holds only {study.paths})", file=sys.stderr)


def _final_status(rows) -> int:
    """Print the distinct errors and the count of trials by status; exit 1 if any trial did not
    finish ok."""
    _report_errors(rows)
    counts: dict[str, int] = {}
    for r in rows:
        kind = r["status"].split(":", 1)[0].strip() or "?"
        counts[kind] = counts.get(kind, 0) + 1
    ok = counts.pop("ok", 0)
    parts = [f"{ok} ok"] + [f"{n} {k}" for k, n in sorted(counts.items())]
    print(f"{len(rows)} trials: {', '.join(parts)}"
          + (" (see the status column of trials.csv)" if counts else ""))
    return EXIT_TRIALS_FAILED if counts else EXIT_OK


def _run_and_report(study, out: Path, args, *, label: str, paper: bool = False) -> int:
    from walker.analysis.report import check_metric, paper_tables, rescue_table, write_compare
    from walker.simulation.experiment import run_study

    metrics = [check_metric(m) for m in getattr(args, "metric", [])]
    rows = run_study(study, out, workers=args.workers, scheduler=args.scheduler,
                     security=cluster_security(args), slots=args.slots,
                     progress=progress_bar(label))
    _note_held_paths(rows, study, out)
    labels = [c.label for c in study.controllers]
    comps = write_compare(rows, out, labels, metrics=metrics, paper=paper)
    from walker.analysis.stats import format_anova

    for c in comps:
        meds = ", ".join(f"{d.controller} {d.median:g}" for d in c.descriptive["resets"])
        totals = ", ".join(f"{d.controller} {d.total:g}" for d in c.descriptive["resets"])
        a = c.anova["resets"]
        print(f"{c.world}: median resets {meds or '-'}; total {totals or '-'}; {c.n_paths} paired "
              f"path{'' if c.n_paths == 1 else 's'}"
              + (f" ({c.n_failed} excluded)" if c.n_failed else "")
              + (f"; {format_anova(a)}" if a else f"; no statistics: {c.note}"))
    if paper:
        rules = (" with the whole-body rules (--hull-check)" if study.options.hull_check
                 else " with the authors' rules")
        if study.options.rng == "c_rand":
            rules += (f", on the authors' C rand() streams (seed {study.seed}; Exp 4's ORCA "
                      "paths: numpy)")
        if study.options.arithmetic == "authors":
            rules += ", in the authors' float32 arithmetic"
        text = (f"# walker{rules} vs the paper (Williams, Bera & Manocha 2021)\n\n"
                + paper_tables(comps) + "\n" + rescue_table(rows))
        (out / "paper.md").write_text(text)
        print(text)
    print(f"-> {out / 'report.md'}, {out / 'stats.json'}, boxplots in {out}")
    return _final_status(rows)


def _cmd_compare(args) -> int:
    from walker.files.worldfile import load_world
    from walker.simulation.experiment import Study

    for w in args.worlds:
        world = load_world(w)
        check_world_settings(world)
        check_streams([world], args.rng, args.seed)
    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    specs = controller_specs(names, args.param, args.reset, args.reset_param)
    study = Study(worlds=tuple(args.worlds), controllers=tuple(specs), paths=args.paths,
                  seed=args.seed, options=sim_options(args), users=args.users or ())
    return _run_and_report(study, Path(args.out), args, label="compare")


def _cmd_paper(args) -> int:
    from walker.files.worldfile import bundled_worlds, load_world
    from walker.simulation.experiment import Study

    exps = [e.strip() for e in args.experiments.split(",") if e.strip()]
    bundled = bundled_worlds()
    worlds = []
    for e in exps:
        if e not in ("exp1", "exp2", "exp3", "exp4") or e not in bundled:
            raise ConfigError(f"unknown experiment {e!r} (expected a subset of exp1,exp2,exp3,exp4)")
        worlds.append(str(bundled[e]))
    from walker.simulation.sim import SimOptions

    seed = args.seed
    if seed is None:
        seed = AUTHORS_SEED if args.rng == "c_rand" else DEFAULT_SEED
    if args.rng == "c_rand":  # Exp 4's ORCA paths keep numpy's streams (SimOptions.world_for)
        loaded = [load_world(w) for w in worlds]
        check_streams([w for w in loaded if w.path.model == "waypoints"], "c_rand", seed)
    specs = controller_specs(["vispoly", "arc", "apf", "s2c"])
    study = Study(worlds=tuple(worlds), controllers=tuple(specs), paths=args.paths, seed=seed,
                  options=SimOptions(hull_check=args.hull_check, rng=args.rng,
                                     arithmetic=args.arithmetic))
    return _run_and_report(study, Path(args.out), args, label="paper", paper=True)


def _cmd_experiment(args) -> int:
    from walker.files.studyfile import load_study
    from walker.files.worldfile import load_world

    sf = load_study(args.study)
    study = sf.study
    if args.paths is not None:
        study = dataclasses.replace(study, paths=args.paths)
    if args.seed is not None:
        study = dataclasses.replace(study, seed=args.seed)
    for w in study.worlds:
        world = load_world(w)
        check_world_settings(world)
        check_streams([world], study.options.rng, study.seed)
    return _run_and_report(study, Path(args.out), args, label=sf.name)


def _validation_targets(items: Sequence[str]) -> list[Path]:
    """The files to check: each file, and every ``*.yaml`` in each folder (sorted, recursive)."""
    out = []
    for item in items:
        p = Path(item)
        try:
            folder = p.is_dir()
        except (OSError, ValueError):  # ValueError: a NUL in the name; load_world says so
            folder = False
        if folder:
            found = sorted(q for q in p.rglob("*.yaml") if q.is_file())
            if not found:
                raise ConfigError(f"{item}: a folder with no .yaml file in it")
            out += found
        else:
            out.append(p)
    return out


def _validate_one(path: Path) -> None:
    """Check a world file, a study file (a mapping with 'worlds' and 'controllers') or an
    environment file (a mapping with 'environment')."""
    from walker.files.studyfile import is_study_file, load_study
    from walker.files.worldfile import load_world

    if is_study_file(path):
        sf = load_study(path)
        for w in sf.study.worlds:
            check_world_settings(load_world(w))
        return
    from walker.files.worldfile import is_environment_file, load_environment

    if is_environment_file(path):  # docs/world-format.md#environment-files
        load_environment(path)
        return
    check_world_settings(load_world(path))


def _cmd_validate(args) -> int:
    from walker.registry import no_imports

    status = EXIT_OK
    for path in _validation_targets(args.worlds):
        try:
            with no_imports() as code:  # validation runs no code a file names
                _validate_one(path)
        except WalkerError as e:
            print(f"walker: error: {e}".replace("\n", "\nwalker: error: "), file=sys.stderr)
            status = EXIT_USAGE
        else:
            names = ", ".join(dict.fromkeys(code))
            print(f"OK {path}" + (f" (names code, not imported so not checked: {names})"
                                  if names else ""))
    return status


def _cmd_import(args) -> int:
    from walker.files.atomic import atomic_write
    from walker.files.envimport import environment_yaml, read_openrdw, read_pasumi

    n = len(args.files)
    if args.format == "pasumi" and n > 2:
        raise ConfigError(f"walker import pasumi takes BOUNDARY.txt [OBSTACLES.txt], got {n} files")
    if args.format == "openrdw" and n != 1:
        raise ConfigError(f"walker import openrdw takes one SPACE.txt, got {n} files")
    geo = read_pasumi(*args.files) if args.format == "pasumi" else read_openrdw(args.files[0])
    out = None if args.out is None else Path(args.out)
    what = " + ".join(Path(f).name for f in args.files)
    text = environment_yaml(geo, name=args.name or (out or Path(args.files[0])).stem,
                            description=f"Imported by 'walker import {args.format}' from {what}")
    if out is None:
        sys.stdout.write(text)
        return EXIT_OK
    _check_import_target(out, args.files)
    atomic_write(out, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    k = len(geo.obstacles)
    print(f"wrote {out}: a boundary of {len(geo.boundary)} vertices and {k} obstacle"
          f"{'' if k == 1 else 's'}; include it with 'physical: {{include: {out.name}}}'")
    return EXIT_OK


def _check_import_target(out: Path, inputs) -> None:
    """``walker import --out`` writes a new file or replaces an environment file: never a device,
    a pipe or a folder (the rename would replace the node itself), never one of its inputs."""
    import os
    import stat

    try:
        st = out.stat()
    except FileNotFoundError:
        return
    except OSError as e:
        raise ConfigError(f"--out {str(out)!r}: {e.strerror or e}") from None
    if not stat.S_ISREG(st.st_mode):
        what = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise ConfigError(f"--out {str(out)!r} is {what}; expected the environment file to write")
    for f in inputs:
        try:
            same = os.path.samefile(out, f)
        except OSError:
            continue
        if same:
            raise ConfigError(f"--out {str(out)!r} is the input file {f!r}; write the "
                              "environment to another file")


def _cmd_list(args) -> int:
    from walker.cli.listing import listing

    print(listing(args.kind, brief=args.brief))
    return EXIT_OK


def _cmd_bench(args) -> int:
    from walker.analysis.bench import BenchSettings, format_rows, run_benchmarks

    names = args.controllers.split(",") if args.controllers else None
    rows = run_benchmarks(BenchSettings(
        controllers=names, paths=args.paths, slots=args.slots, repeats=args.repeats,
        trial_paths=args.trial_paths, memory_paths=args.memory_paths,
        paper_paths=args.paper_paths, rows=args.rows, users=args.users,
        waypoints=args.waypoints, edges=args.edges, frames_edges=args.frames_edges,
        queries=args.queries, plot=args.plot, live_users=args.live_users,
        live_seconds=args.live_seconds))
    print(format_rows(rows))
    return 0


def _commands() -> dict:
    from walker.cli import live as cli_live
    from walker.cli import pictures as cli_render

    return {"run": _cmd_run, "compare": _cmd_compare, "paper": _cmd_paper,
            "experiment": _cmd_experiment, "validate": _cmd_validate, "list": _cmd_list,
            "import": _cmd_import,
            "bench": _cmd_bench,
            **cli_render.COMMANDS, **cli_live.COMMANDS}


def main(argv: Sequence[str] | None = None) -> int:
    from walker.registry import on_import

    on_import(lambda message: print(f"walker: note: {message}", file=sys.stderr, flush=True))
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as e:  # argparse has printed its one line (or --help / --version)
        return int(e.code or 0)
    try:
        return _commands()[args.command](args)
    except WalkerError as e:
        print(f"walker: error: {e}".replace("\n", "\nwalker: error: "), file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # the output went to a closed pipe (e.g. '| head'): nothing to say
        sys.stderr.close()
        return EXIT_OK
    except KeyboardInterrupt:
        print("walker: interrupted; every finished trial is kept in the output folder — run the "
              "same command again to resume", file=sys.stderr)
        return EXIT_INTERRUPTED

