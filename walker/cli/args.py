"""Shared pieces of the ``walker`` command line: argument types, the error-exiting parser, the
options every trial command takes, building controller specs from them, checking a world's
settings, the progress bar."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from walker.errors import ConfigError
from walker.params import Scalar, parse_scalar

EXIT_OK = 0
EXIT_TRIALS_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    """walker's parsers: whole option names only (no prefixes), a suggestion for a misspelled
    option or command, every error one line and exit status 2."""

    _sub = ""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("allow_abbrev", False)  # '--path 2' must not run as '--paths 2'
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # one line, exit 2 (argparse's own contract)
        command = " ".join(filter(None, ("walker", self._sub, "--help")))
        self.exit(EXIT_USAGE, f"walker: error: {message} (see '{command}')\n")

    def parse_known_args(self, args=None, namespace=None):
        tokens = list(sys.argv[1:] if args is None else args)
        self._check_names(tokens)
        return super().parse_known_args(tokens, namespace)

    def _check_names(self, tokens: list[str]) -> None:
        """Refuse an unknown option of this parser, or an unknown command, naming the closest."""
        import difflib

        from walker.errors import suggest

        commands = next((a.choices for a in self._actions
                         if isinstance(a, argparse._SubParsersAction)), None)
        for tok in tokens:
            if tok == "--":
                return
            if not tok.startswith("-") or tok == "-" or " " in tok or (
                    self._negative_number_matcher.match(tok)
                    and not self._has_negative_number_optionals):
                if commands is not None:  # the command: its own parser checks the rest
                    if tok not in commands:
                        self.error(f"unknown command {tok!r}{suggest(tok, commands)}")
                    return
                continue
            name = tok.split("=", 1)[0] if tok.startswith("--") else tok
            if name not in self._option_string_actions:
                known = {o.lstrip("-"): o for o in self._option_string_actions}  # not the '--'
                bare = name.lstrip("-")
                close = [k for k in known if bare and k.startswith(bare)]  # an abbreviation
                if len(close) != 1:
                    close = difflib.get_close_matches(bare, list(known), n=1)
                hint = f" (did you mean {known[close[0]]!r}?)" if close else ""
                self.error(f"unknown option {name!r}{hint}")


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def _paths(text: str) -> int:
    """A number of paths: a positive integer up to MAX_PATHS."""
    from walker.defaults import MAX_PATHS

    n = _positive_int(text)
    if n > MAX_PATHS:
        raise argparse.ArgumentTypeError(f"expected at most {MAX_PATHS:,} paths, got {text!r}")
    return n


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return v


def _param(text: str) -> tuple[str, Scalar]:
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return key.strip(), parse_scalar(value)


def _users(text: str) -> tuple[int, ...]:
    from walker.defaults import MAX_USERS

    try:
        values = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of users or a comma-separated list "
                                         f"(e.g. 1,2,4), got {text!r}") from None
    if not values or any(not 1 <= v <= MAX_USERS for v in values) or len(set(values)) < len(values):
        raise argparse.ArgumentTypeError(f"expected distinct numbers of users in [1, {MAX_USERS}], "
                                         f"got {text!r}")
    return values


def _edge_counts(text: str) -> tuple[int, ...]:
    from walker.files.bigworlds import MIN_EDGES

    try:
        values = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated edge counts (e.g. 20,200), "
                                         f"got {text!r}") from None
    if not values or any(v < MIN_EDGES for v in values):
        raise argparse.ArgumentTypeError(f"expected edge counts of at least {MIN_EDGES}, "
                                         f"got {text!r}")
    return values


def _world_file(text: str) -> str:
    if not Path(text).is_file():
        raise argparse.ArgumentTypeError(f"no such world file: {text!r}")
    return text


def _out_path(text: str) -> str:
    """An output file or folder: an empty path would mean the current folder, never meant."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a file or folder, got an empty path")
    return text


def _scheduler(text: str) -> str:
    """A Dask scheduler address, ``PROTOCOL://HOST:PORT`` (tcp, tls, ucx, inproc, ws, wss)."""
    import re

    if not re.fullmatch(r"(tcp|tls|ucx|inproc|ws|wss)://[^\s/:]+(:\d{1,5})?", text):
        raise argparse.ArgumentTypeError(f"expected a Dask scheduler address such as "
                                         f"tcp://127.0.0.1:8786, got {text!r}")
    return text


def _names(registry) -> str:
    return ", ".join(registry)


def add_execution_options(p: argparse.ArgumentParser, *, writes: str = "") -> None:
    """Where results go and what runs them (run, compare, paper, experiment); ``writes``: the
    files the command adds to trials.csv and study.json."""
    p.add_argument("--out", type=_out_path, required=True, metavar="DIR",
                   help="output folder: trials.csv (a row per finished trial; resumable), "
                        "study.json (what the study is)" + (f", {writes}" if writes else ""))
    p.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                   help="worker processes (default: all cores; results equal a serial run)")
    p.add_argument("--scheduler", type=_scheduler, default=None, metavar="tcp://HOST:PORT",
                   help="run on a Dask cluster instead (needs the 'dask' extra); whoever reaches "
                        "it can run code on its workers (docs/model.md#clusters)")
    for flag, what in (("--tls-ca-file", "the certificate authority"),
                       ("--tls-cert", "this client's certificate"),
                       ("--tls-key", "this client's private key")):
        p.add_argument(flag, type=_out_path, default=None, metavar="PEM",
                       help=f"{what} (PEM) for a tls:// --scheduler")
    p.add_argument("--slots", type=_positive_int, default=16, metavar="K",
                   help="trials simulated in lockstep per task (default: %(default)s; results "
                        "do not depend on it)")


def add_trial_options(p: argparse.ArgumentParser, *, multi: bool, one_path: bool) -> None:
    """The options of every command that simulates: which controller(s), their parameters, the
    reset policy, the paths, the seed and the rules (run, compare, render, plot)."""
    from walker.controllers import CONTROLLERS
    from walker.resets import RESET_POLICIES

    choices = f"{_names(CONTROLLERS)}, or an import path package.module:Class"
    if multi:
        p.add_argument("--controllers", default="vispoly,arc,apf,s2c", metavar="A,B,...",
                       help=f"comma-separated controllers (default: %(default)s); {choices}")
    else:
        p.add_argument("--controller", required=True, metavar="NAME", help=choices)
    p.add_argument("--param", action="append", type=_param, default=[],
                   metavar="[CONTROLLER.]NAME=VALUE",
                   help="controller parameter (repeatable); 'arc.smoothing=working' sets it for "
                        "arc only, a bare NAME for every controller that has it ('walker list' "
                        "shows the parameters)")
    p.add_argument("--reset", default=None, metavar="NAME",
                   help=f"reset policy (default: the world's setting, else the controller's "
                        f"own): {_names(RESET_POLICIES)}, or package.module:Class")
    p.add_argument("--reset-param", action="append", type=_param, default=[], metavar="NAME=VALUE",
                   help="reset-policy parameter (repeatable), e.g. normal=line")
    if one_path:
        p.add_argument("--path", type=_seed, default=0, metavar="K",
                       help="which path: its index, as in trials.csv (default: %(default)s)")
    else:
        p.add_argument("--paths", type=_paths, default=100, metavar="N",
                       help="how many paths: indices 0..N-1, the same for every controller "
                            "(default: %(default)s)")
    p.add_argument("--seed", type=_seed, default=0, help="run seed (default: %(default)s)")
    if one_path:
        p.add_argument("--users", type=_positive_int, default=None, metavar="N",
                       help="users sharing the physical room, each on their own path (default: "
                            "the world file's user.count)")
        p.add_argument("--user", type=_seed, default=0, metavar="K",
                       help="whose virtual world to show, 0..N-1 (default: %(default)s)")
    else:
        p.add_argument("--users", type=_users, default=None, metavar="N[,N...]",
                       help="users sharing the physical room, each on their own path (default: "
                            "the world file's user.count); a list, e.g. 1,2,4, runs each and "
                            "reports resets per user against the number of users")
    p.add_argument("--hull-check", action="store_true",
                   help="force the whole-body rules (the default of a world file) also in a world "
                        "that chooses the authors' centre-only check, e.g. the paper's")
    p.add_argument("--authors-antiparallel", action="store_true",
                   help="keep the authors' zero-gain reset for a target exactly behind the user")
    add_stream_options(p)


def add_stream_options(p: argparse.ArgumentParser) -> None:
    """``--rng`` and ``--arithmetic``: the authors' random stream and float32 arithmetic."""
    from walker.defaults import ARITHMETIC_MODES, PATH_RNGS

    p.add_argument("--rng", choices=PATH_RNGS, default=None,
                   help="random stream of waypoint paths (default: the world's path.rng, numpy): "
                        "c_rand is the authors' C rand() stream seeded with --seed (3226288 is "
                        "their run), one stream across the paths of a run (docs/model.md#c-rand)")
    p.add_argument("--arithmetic", choices=ARITHMETIC_MODES, default=None,
                   help="default: the world's simulation.arithmetic (float64); authors: the "
                        "authors' float32 where it decides ties (docs/model.md#arithmetic)")


def sim_options(args, *, trace: bool = False):
    """The :class:`~walker.simulation.sim.SimOptions` of parsed trial options."""
    from walker.simulation.sim import SimOptions

    users = args.users if isinstance(args.users, int) else None
    return SimOptions(antiparallel_fix=not args.authors_antiparallel, hull_check=args.hull_check,
                      trace=trace, users=users, rng=args.rng, arithmetic=args.arithmetic)


def check_streams(worlds, rng: str | None, seed: int) -> None:
    """ConfigError unless every world's paths can be drawn from its stream (``--rng`` or its
    ``path.rng``) with ``seed``: ``c_rand`` needs waypoint paths, static rooms and a 32-bit seed."""
    from walker.paths import check_rng, path_rng

    for world in worlds:
        check_rng(world, rng or path_rng(world), seed)


def _split_params(names: Sequence[str], params) -> dict[str, list[tuple[str, Scalar]]]:
    """Each controller's parameters: ``CONTROLLER.NAME=VALUE`` for that one, a bare ``NAME`` for
    every controller that has the parameter (ConfigError if none does)."""
    from walker.controllers import CONTROLLERS

    out: dict[str, list[tuple[str, Scalar]]] = {n: [] for n in names}
    for key, value in params:
        owner, dot, pname = key.rpartition(".")
        if dot and owner in out:
            out[owner].append((pname, value))
            continue
        if dot and ":" not in owner and owner not in out and owner in CONTROLLERS:
            raise ConfigError(f"--param {key}={value}: controller {owner!r} is not among "
                              f"{', '.join(names)}")
        having = [n for n in names if key in CONTROLLERS.resolve(n).PARAMS]
        if len(names) == 1:
            having = list(names)  # the controller itself reports an unknown parameter
        if not having:
            raise ConfigError(f"--param {key}={value}: no controller among {', '.join(names)} "
                              f"has a parameter {key!r} (use CONTROLLER.{key}=VALUE, and 'walker "
                              "list' for the parameters)")
        for n in having:
            out[n].append((key, value))
    return out


def controller_specs(names: Sequence[str], params=(), reset=None, reset_params=()):
    """Controller specs for a study, checked now (with suggestions) rather than in a worker."""
    from walker.controllers import CONTROLLERS, make_controller
    from walker.resets import make_reset_policy
    from walker.simulation.experiment import ControllerSpec

    if not names:
        raise ConfigError(f"no controller given (choose from {_names(CONTROLLERS)})")
    for n in names:
        CONTROLLERS.resolve(n)
    per = _split_params(names, params)
    specs = []
    for name in names:
        spec = ControllerSpec(name=name, params=tuple(per[name]), reset=reset,
                              reset_params=tuple(reset_params))
        ctrl = make_controller(name, **dict(per[name]))
        make_reset_policy(reset or ctrl.default_reset, **dict(reset_params))
        specs.append(spec)
    if len({s.label for s in specs}) != len(specs):
        raise ConfigError(f"a controller is listed twice: {', '.join(names)}")
    return specs


def cluster_security(args):
    """Dask's TLS settings from ``--tls-ca-file``, ``--tls-cert`` and ``--tls-key`` (None without
    them), checked before anything runs."""
    from walker.simulation.cluster import ClusterTLS

    files = (args.tls_ca_file, args.tls_cert, args.tls_key)
    if not any(files):
        return None
    if not (args.scheduler or "").startswith("tls://"):
        raise ConfigError("--tls-ca-file, --tls-cert and --tls-key are for a tls:// --scheduler")
    if not all(files):
        raise ConfigError("--tls-ca-file, --tls-cert and --tls-key go together (the authority, "
                          "this client's certificate and its key)")
    return ClusterTLS(*files).security()


def check_world_settings(world) -> None:
    """Controller settings in a world file must name real controllers and parameters."""
    from walker.controllers import CONTROLLERS, make_controller
    from walker.errors import WorldError, suggest
    from walker.registry import ImportPathNotChecked, no_imports
    from walker.resets import make_reset_policy

    for name, setting in world.controllers.items():
        where = setting.origin.get("", str(world.source))
        with no_imports():  # a module:Class named here is imported only by a run that uses it
            known = name in CONTROLLERS
        if not known:
            raise WorldError(f"unknown controller {name!r}{suggest(name, CONTROLLERS)}",
                             path=where)  # where = "FILE:LINE key.path"
        try:
            with no_imports():
                try:
                    make_controller(name, **dict(setting.params))
                except ImportPathNotChecked:
                    pass
                if setting.reset:
                    try:
                        make_reset_policy(setting.reset)
                    except ImportPathNotChecked:
                        pass
        except ConfigError as e:
            msg = str(e)
            bad = (next((k for k in setting.params if repr(k) in msg), None)
                   or next((k for k in setting.params if k in msg), "reset"))
            raise WorldError(msg, path=setting.origin.get(bad, where)) from None


def progress_bar(total_label: str):
    """A ``progress(done, total)`` callback drawing a tqdm bar on stderr (off when not a tty)."""
    from tqdm import tqdm

    bar = None

    def update(done: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=total, unit="trial", desc=total_label, file=sys.stderr,
                       dynamic_ncols=True, disable=None)
        bar.n = done
        bar.refresh()
        if done >= total:
            bar.close()

    return update
