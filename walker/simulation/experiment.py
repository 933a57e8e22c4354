"""Studies: worlds × controllers × paths, run in parallel, appended crash-safely, resumable.

Trial k of a world is the same path (start poses and virtual path from ``(seed, k)``) for every
controller, so results are paired as in the paper. Work is cut into *tasks* (a batch of paths of
one world and one controller, run in lockstep by :class:`walker.simulation.sim.BatchSimulation`); tasks run in
worker processes (``workers``) or on a Dask cluster (``scheduler``), and every finished trial is
appended to ``trials.csv`` at once (flushed and fsynced). Re-running the same study in the same
folder skips the trials already there; a folder written by a different study is refused. When the
study completes, ``trials.csv`` is rewritten in canonical order (world, controller, path), so its
content does not depend on the schedule, the number of workers or interruptions (except the
``wall_time_s`` column).
"""

from __future__ import annotations

import ctypes
import dataclasses
import json
import os
import signal
import sys
import traceback
from collections import OrderedDict
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from walker.errors import ConfigError, SamplingError, WalkerError
from walker.files.atomic import atomic_write
from walker.files.bundle import WorldBundle, bundle_world, load_bundle
from walker.params import Scalar
from walker.simulation.results import ResultsFile as _ResultsFile
from walker.simulation.results import TrialResult, column_changes, read_trials
from walker.simulation.sim import BatchSimulation, SimOptions

__all__ = [
    "ControllerSpec",
    "Study",
    "run_study",
    "read_trials",
    "TRIALS_FILE",
    "MANIFEST_FILE",
]

TRIALS_FILE = "trials.csv"
MANIFEST_FILE = "study.json"
DASK_CONNECT_TIMEOUT_S = 10
"""How long a run waits for ``--scheduler`` to answer before it gives up with one line."""
POOL_WINDOW = 64
"""Tasks per worker process taken ahead of the running ones (to run the biggest first)."""
DASK_IN_FLIGHT = 1024
"""Most tasks submitted to a Dask scheduler at once; more follow as results come back."""
LOCK_FILE = ".walker.lock"
"""Held (``flock``) by the run writing the folder: a second run into it is refused."""


@dataclass(frozen=True, slots=True, kw_only=True)
class ControllerSpec:
    """A controller by name with parameter overrides and an optional reset policy."""

    name: str
    params: tuple[tuple[str, Scalar], ...] = ()
    reset: str | None = None
    reset_params: tuple[tuple[str, Scalar], ...] = ()

    @property
    def label(self) -> str:
        """Name used in result tables, e.g. ``vispoly`` or ``vispoly[bisector=angular]``."""
        parts = [f"{k}={v}" for k, v in self.params]
        if self.reset:
            parts.append(f"reset={self.reset}")
        parts += [f"reset.{k}={v}" for k, v in self.reset_params]
        return f"{self.name}[{','.join(parts)}]" if parts else self.name

    def build(self, world):
        """Controller and reset policy for ``world`` (world-file settings, then these overrides)."""
        from walker.controllers import make_controller
        from walker.resets import make_reset_policy

        setting = world.controllers.get(self.name)
        params = dict(setting.params) if setting else {}
        params.update(self.params)
        controller = make_controller(self.name, **params)
        reset = self.reset or (setting.reset if setting and setting.reset else None)
        reset = reset or controller.default_reset
        reset_setting = world.resets.get(reset)
        reset_params = dict(reset_setting.params) if reset_setting else {}
        reset_params.update(self.reset_params)
        return controller, make_reset_policy(reset, **reset_params)


@dataclass(frozen=True, slots=True, kw_only=True)
class Study:
    """What to run: world files, controllers, paths 0..paths-1, one seed, and the numbers of
    users sharing the room (``users``: each value is a sweep point; empty: each world's own
    ``user.count``)."""

    worlds: tuple[str, ...]
    controllers: tuple[ControllerSpec, ...]
    paths: int
    seed: int
    options: SimOptions = field(default_factory=SimOptions)
    users: tuple[int, ...] = ()
    sweep: tuple[tuple[str, tuple], ...] = ()
    """World variants, a grid: ``(("room_size_m", (5, 10, 15)), ("path_model", (...)))``; every
    combination is run for every world (:mod:`walker.files.variants`)."""

    def variants(self) -> list[tuple[tuple[str, object], ...]]:
        """Every combination of the sweep's values (one empty variant without a sweep)."""
        import itertools

        keys = [k for k, _ in self.sweep]
        return [tuple(zip(keys, combo, strict=True))
                for combo in itertools.product(*(v for _, v in self.sweep))]

    def manifest(self, bundles: Mapping[str, WorldBundle] | None = None) -> dict:
        """Identity of the study, stored in the output folder to refuse mixing studies.

        ``bundles`` are the worlds as read for the run (:func:`bundle_world` of each file by
        default): the hashes are those of the bytes the trials load. A forced path stream or
        arithmetic (``SimOptions.rng`` / ``arithmetic``) is recorded when given, so that folders
        of studies without them keep their manifest.
        """
        from walker import __version__

        bundles = bundles or _bundles(self)

        m = {
            # the version that wrote the folder: another version's trials are not mixed in
            "walker": __version__,
            # by name and content, not by absolute path: a moved output folder still resumes
            "worlds": [_world_identity(bundles[w]) for w in self.worlds],
            "controllers": [c.label for c in self.controllers],
            "seed": self.seed,
            "antiparallel_fix": self.options.antiparallel_fix,
            "hull_check": self.options.hull_check,
            "users": list(self.users),
            "sweep": {k: list(v) for k, v in self.sweep},
        }
        for key in ("rng", "arithmetic"):
            value = getattr(self.options, key)
            if value is not None:
                m[key] = value
        return m


def _bundles(study: Study) -> dict[str, WorldBundle]:
    """Each world of ``study`` read once: what its manifest hashes and its tasks load."""
    return {wf: bundle_world(wf) for wf in dict.fromkeys(study.worlds)}


def _world_identity(bundle: WorldBundle) -> dict:
    """A world file by name and content, with the environment files it includes and every other
    file it names (trajectory, waypoint and replay CSVs): a changed file changes the study, so a
    folder of its trials is not resumed with the new one (docs/studies.md#running-resuming-extending)."""
    (main, _, sha), *rest = bundle.files
    out: dict = {"file": Path(main).name, "sha256": sha}
    inc = [(p, h) for p, _, h in rest if p in bundle.includes]
    if inc:
        out["includes"] = [{"file": Path(p).name, "sha256": h} for p, h in inc]
    here = Path(main).parent
    reads = [(p, h) for p, _, h in rest if p not in bundle.includes]
    if reads:  # relative to the world file, so that a moved folder of both still resumes
        out["reads"] = [{"file": os.path.relpath(p, here), "sha256": h} for p, h in reads]
    return out


# --- work units --------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class _Task:
    """The same paths of one world walked by one or more controllers: each path is generated
    once and walked by every controller in turn (ORCA crowds are costly to generate)."""

    world_file: str
    """As the study names it (messages only: workers load ``bundle``)."""
    bundle: WorldBundle
    controllers: tuple[ControllerSpec, ...]
    seed: int
    paths: tuple[int, ...]
    options: SimOptions
    variant: tuple[tuple[str, object], ...] = ()


# per-process cache: a worker loads each world (and variant) once; a long-lived Dask worker
# keeps only the most recent ones
_WORLDS: OrderedDict[tuple[str, tuple], object] = OrderedDict()
_WORLDS_KEPT = 32


def _load(bundle: WorldBundle, variant: tuple[tuple[str, object], ...] = ()):
    """The world of ``bundle`` with ``variant`` applied, from the bundle's bytes alone (the
    submitting process and every worker load the same: docs/model.md#clusters)."""
    from walker.files.variants import apply_variant

    key = (bundle.digest, variant)
    if key not in _WORLDS:
        base = _WORLDS.get((bundle.digest, ()))
        if base is None:
            base = load_bundle(bundle)
        _WORLDS[key] = apply_variant(base, variant) if variant else base
        while len(_WORLDS) > _WORLDS_KEPT:
            _WORLDS.popitem(last=False)
    _WORLDS.move_to_end(key)
    return _WORLDS[key]


def _run_task(task: _Task) -> list[TrialResult]:
    """Run one task; a failure becomes failed results (with the reason), never a lost study."""
    import time

    world = _load(task.bundle, task.variant)
    trials, generation_s = [], []
    out: list[TrialResult] = []
    for spec in task.controllers:
        try:
            controller, policy = spec.build(world)
            sim = BatchSimulation(world, controller, policy, seed=task.seed,
                                  n_slots=len(task.paths), options=task.options)
            users = sim.users
            if controller.carries_memory:  # one chain over the run's paths
                results = list(sim.run(task.paths))
            else:
                while len(trials) < len(task.paths):  # generated once, for the first controller
                    t0 = time.perf_counter()
                    # sim.generate: the path as the run's options draw it (rng, arithmetic)
                    trials.append(sim.generate(task.paths[len(trials)]))
                    generation_s.append(time.perf_counter() - t0)
                share = dict(zip(task.paths, generation_s, strict=True))
                # as if generated for this controller: wall_time_s includes its path's generation
                results = [dataclasses.replace(r, wall_time_s=r.wall_time_s + share[r.path] / users)
                           for r in sim.run_trials(trials)]
        except SamplingError as e:  # name the world: the sampler knows only its environment
            raise SamplingError(f"{task.world_file}: {e}") from None
        except WalkerError:
            raise
        except Exception as e:  # noqa: BLE001 - a crashing trial must not kill the study
            out += _failed(world.label, task, spec, crash_reason(e))
            continue
        out += [_relabel(r, spec.label) for r in results]
    return out


TRACEBACK_FRAMES = 3
"""Innermost frames of a crash kept in its trial's status."""


def crash_reason(e: BaseException) -> str:
    """The status of a trial that raised ``e``, on one line: ``error: Type: message (at
    FILE:LINE in FUNCTION) [the innermost frames]``. The place is the innermost frame of code
    outside walker and Python's libraries (a plugin's), else the innermost frame."""
    import sysconfig

    frames = traceback.extract_tb(e.__traceback__)
    ours = [str(Path(__file__).resolve().parents[1])] + [
        sysconfig.get_paths()[k] for k in ("stdlib", "platstdlib", "purelib", "platlib")]

    def foreign(f: traceback.FrameSummary) -> bool:
        name = str(Path(f.filename).resolve()) if not f.filename.startswith("<") else f.filename
        return not any(name.startswith(root + os.sep) for root in ours)

    reason = f"error: {type(e).__name__}: {e}"
    place = next((f for f in reversed(frames) if foreign(f)), frames[-1] if frames else None)
    if place is not None:
        reason += f" (at {place.filename}:{place.lineno} in {place.name})"
    inner = " | ".join(f"{f.filename}:{f.lineno} in {f.name}: {(f.line or '').strip()}"
                       for f in frames[-TRACEBACK_FRAMES:])
    return f"{reason} [{inner}]".replace("\n", " ")


def crash_summary(status: str) -> str | None:
    """What :func:`crash_reason` put in a status, without ``error:`` and the frames (None for a
    status that is not an error)."""
    import re

    if not status.startswith("error: "):
        return None
    text = status[len("error: "):]
    m = re.search(r" \(at [^()]+:\d+ in [^()]+\)(?= \[)", text)
    return text[:m.end()] if m else text.split(" [Traceback", 1)[0]


def _relabel(r: TrialResult, label: str) -> TrialResult:
    from dataclasses import replace

    return r if r.controller == label else replace(r, controller=label)


def _failed(world: str, task: _Task, spec: ControllerSpec, reason: str) -> list[TrialResult]:
    """One failed row per user of each of the task's trials for controller ``spec``."""
    nan = float("nan")
    n = task.options.users or 1
    return [TrialResult(
        world=world, controller=spec.label, reset_policy=spec.reset or "",
        users=n, path=path, user=u, seed=task.seed, resets=-1, virtual_distance_m=nan,
        physical_distance_m=nan, frames=0, reset_frames=0, undone_frames=0,
        virtual_contact_frames=0, collisions=0, collision_frames=0, escaped_resets=0,
        sim_time_s=0.0, wall_time_s=0.0, status=reason,
    ) for path in task.paths for u in range(n)]


# --- the results file (walker.simulation.results) ----------------------------------------------
def _check_manifest(out: Path, study: Study, bundles: Mapping[str, WorldBundle]) -> None:
    manifest = study.manifest(bundles)
    path = out / MANIFEST_FILE
    trials = out / TRIALS_FILE
    if path.exists() and path.stat().st_size == 0 and not _has_rows(trials):
        # an empty manifest beside no trials: left by an older walker that ran out of disk while
        # writing it (it is written atomically now); nothing was run into the folder
        path.unlink()
    if path.exists():
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:  # UnicodeDecodeError is a ValueError
            raise ConfigError(f"{path}: unreadable study manifest ({e})") from None
        if not isinstance(old, dict):
            raise ConfigError(f"{path}: not a study manifest (a JSON {type(old).__name__}, "
                              "expected an object); use another --out folder")
        wrote = old.get("walker")
        if wrote != manifest["walker"]:
            changed = column_changes(str(wrote)) if isinstance(wrote, str) else ""
            raise ConfigError(
                f"{out}: written by walker {wrote if isinstance(wrote, str) else '(unknown)'}; "
                f"this is walker {manifest['walker']}"
                + (f" (trials.csv's columns changed since: {changed})" if changed else "")
                + "; see CHANGELOG.md, and use another --out folder")
        if old != manifest:
            diff = [k for k in {**old, **manifest} if old.get(k) != manifest.get(k)]
            raise ConfigError(
                f"{out}: holds results of a different study (differs in: {', '.join(diff)}); "
                "use another --out folder"
            )
    elif trials.exists():
        raise ConfigError(f"{out}: has {TRIALS_FILE} but no {MANIFEST_FILE}; use another --out")
    else:
        text = json.dumps(manifest, indent=2) + "\n"
        atomic_write(path, lambda tmp: tmp.write_text(text), fsync=True)


def _check_world_labels(study: Study, bundles: Mapping[str, WorldBundle]) -> None:
    """Refuse two worlds whose trials would share a ``world`` label: ``trials.csv`` tells worlds
    apart by it, so the second's rows would replace the first's."""
    seen: dict[str, str] = {}
    for wf in study.worlds:
        label = _load(bundles[wf]).label
        if label in seen:
            same = Path(seen[label]).resolve() == Path(wf).resolve()
            why = ("is listed twice" if same else
                   f"its trials would be labelled {label!r} like those of {seen[label]} "
                   "(trials.csv tells worlds apart by file name); rename one of the files")
            raise ConfigError(f"{wf}: {why}")
        seen[label] = wf


def _has_rows(trials: Path) -> bool:
    """Whether ``trials`` exists with more than its header line."""
    try:
        with open(trials, "rb") as fh:
            fh.readline()
            return bool(fh.readline())
    except FileNotFoundError:
        return False


@contextmanager
def _folder_lock(out: Path) -> Iterator[None]:
    """Hold ``out`` for this run (an exclusive ``flock`` on :data:`LOCK_FILE`): a second run into
    the same folder, in this process or another, is refused instead of losing rows when each
    rewrites the file with its own (docs/studies.md#output-folder)."""
    import fcntl

    try:
        fh = open(out / LOCK_FILE, "a+", encoding="utf-8")  # noqa: SIM115 - held for the run
    except OSError as e:
        raise ConfigError(f"cannot write to output folder {out}: {e.strerror or e}") from None
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.seek(0)
        holder = fh.read(32).strip()
        fh.close()
        who = f" (process {holder})" if holder.isdigit() else ""
        raise ConfigError(f"{out}: another walker run is writing to this folder{who}; wait for "
                          "it to finish, or use another --out") from None
    try:
        fh.seek(0)
        fh.truncate()
        fh.write(f"{os.getpid()}\n")
        fh.flush()
        yield
    finally:
        fh.close()  # releases the lock


# --- running -------------------------------------------------------------------------------------
def _tasks(study: Study, done, slots: int, bundles: Mapping[str, WorldBundle], *,
           split: bool = False) -> Iterator[_Task]:
    """The study's unfinished trials as tasks of at most ``slots`` paths, made as they are taken:
    memory does not grow with the number of paths. Path k goes to the task of paths
    ``k // slots * slots`` onward; the controllers that still need the same paths of it share a
    task (each path is generated once), or with ``split`` each gets its own.

    ``done`` may grow while tasks are taken (it is the results file's): a path is in one task
    only, so the rows written meanwhile are never those of a task still to be made.
    """
    from walker.files.variants import variant_label

    for wf in study.worlds:
        bundle = bundles[wf]  # what a worker loads: it may share no disk with us
        world = _load(bundle)
        try:  # a list of fixed start poses must cover every path, before any trial runs
            world.path.start_of(study.paths - 1)
        except ConfigError as e:
            raise ConfigError(f"{wf}: {e}") from None
        for variant in study.variants():
            label = variant_label(world.label, variant)
            for n in study.users or (world.user.count,):
                options = dataclasses.replace(study.options, users=n)
                for start in range(0, study.paths, slots):
                    chunk = range(start, min(start + slots, study.paths))
                    groups: list[tuple[tuple[int, ...], list[ControllerSpec]]] = []
                    for c in study.controllers:
                        # a trial of n users is done when every user's row is there
                        todo = tuple(p for p in chunk if any(
                            (label, c.label, n, p, u) not in done for u in range(n)))
                        same = None if split else next((g for g in groups if g[0] == todo), None)
                        if same is not None:
                            same[1].append(c)
                        elif todo:
                            groups.append((todo, [c]))
                    for todo, specs in groups:
                        yield _Task(wf, bundle, tuple(specs), study.seed, todo, options, variant)


def _count(tasks: Iterable[_Task]) -> tuple[int, int, int]:
    """(tasks, tasks if split per controller, trials) of a stream of tasks, a trial counted once
    per user. Split, a task of k controllers is k tasks of the same paths."""
    n = n_split = total = 0
    for t in tasks:
        n += 1
        n_split += len(t.controllers)
        total += len(t.paths) * len(t.controllers) * (t.options.users or 1)
    return n, n_split, total


def _warm_up(study: Study, bundles: Mapping[str, WorldBundle], *, show: bool) -> None:
    """Compile the study's kernels here, once, before any trial starts (a first run after
    install): worker processes then find them compiled instead of each compiling them at once,
    and the compiling line comes before the trials' progress bar (docs/model.md#compilation)."""
    from contextlib import nullcontext

    from walker.simulation.compiling import progress_line, warm_up

    jobs, seen = [], set()
    for wf in study.worlds:
        for variant in study.variants():
            world = _load(bundles[wf], variant)
            for n in study.users or (world.user.count,):
                options = dataclasses.replace(study.options, users=n)
                for c in study.controllers:
                    key = (bundles[wf].digest, variant, n, c.label)
                    if key not in seen:
                        seen.add(key)
                        jobs.append((world, c, options))
    with progress_line() if show else nullcontext():
        try:
            sims = []
            for world, c, options in jobs:
                controller, policy = c.build(world)
                sims.append((c.label, BatchSimulation(world, controller, policy, seed=study.seed,
                                                      n_slots=options.users or 1,
                                                      options=options)))
            warm_up(sims)
        except Exception:  # noqa: BLE001 - the trial meets the same error and records it
            pass


def _serial(tasks: Iterable[_Task]) -> Iterator[list[TrialResult]]:
    for t in tasks:
        yield _run_task(t)


_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _init_worker() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    if sys.platform.startswith("linux"):  # a killed parent must not leave workers computing
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):
            pass


def _task_size(task: _Task) -> int:
    """A task's relative cost for scheduling: trials × controllers × users, ORCA paths (whose
    crowds are simulated when the path is generated) counted double."""
    orca = _load(task.bundle, task.variant).path.model == "orca"
    return len(task.paths) * len(task.controllers) * (task.options.users or 1) * (2 if orca else 1)


def _pool(tasks: Iterable[_Task], workers: int) -> Iterator[list[TrialResult]]:
    """Run tasks in worker processes, at most ``workers`` in flight.

    Tasks are taken from ``tasks`` into a window of at most :data:`POOL_WINDOW` × ``workers``,
    and the biggest in the window goes first, so that no worker is left alone with a big one at
    the end (a study of fewer tasks runs them biggest first).

    A worker that dies (killed, out of memory, a crash in compiled code) breaks the pool and
    every in-flight task with it; those tasks are then re-run one at a time in a fresh process of
    their own, so only the one that really kills its worker is recorded as failed, and the rest
    of the study goes on in a new pool.
    """
    import heapq
    import itertools

    source = iter(tasks)
    order = itertools.count()
    window: list[tuple[int, int, _Task]] = []  # (-size, arrival, task): a heap, biggest first

    def refill() -> None:
        while len(window) < POOL_WINDOW * workers:
            t = next(source, None)
            if t is None:
                return
            heapq.heappush(window, (-_task_size(t), next(order), t))

    refill()
    while window:
        broken: list[_Task] = []  # in flight when the pool broke
        pool_ok = True
        with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker) as ex:
            running: dict[Future, _Task] = {}
            try:
                while window or running:
                    while window and len(running) < workers and pool_ok:
                        t = window[0][2]
                        try:
                            f = ex.submit(_run_task, t)
                        except BrokenProcessPool:  # a worker died before its future said so
                            pool_ok = False
                            break
                        heapq.heappop(window)
                        running[f] = t
                        refill()
                    if not running:
                        break
                    finished, _ = wait(running, return_when=FIRST_COMPLETED)
                    for f in finished:
                        t = running.pop(f)
                        try:
                            result = f.result()
                        except BrokenProcessPool:
                            pool_ok = False
                            broken.append(t)
                            continue
                        yield result
            finally:
                for f in running:
                    f.cancel()
        for t in broken:
            yield _isolated(t)


def _isolated(task: _Task) -> list[TrialResult]:
    with ProcessPoolExecutor(max_workers=1, initializer=_init_worker) as ex:
        try:
            return ex.submit(_run_task, task).result()
        except BrokenProcessPool:
            label = _load(task.bundle, task.variant).label
            reason = ("error: the worker process died while running this task (killed, out of "
                      "memory, or a crash in compiled code)")
            return [r for spec in task.controllers for r in _failed(label, task, spec, reason)]


def _dask(tasks: Iterable[_Task], scheduler: str, security=None) -> Iterator[list[TrialResult]]:
    import itertools

    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        from walker.errors import DependencyNotInstalled

        raise DependencyNotInstalled(
            "--scheduler needs Dask: pip install 'walker[dask]'"
        ) from None
    try:
        client = Client(scheduler, timeout=DASK_CONNECT_TIMEOUT_S, security=security)
    except (OSError, ValueError, TypeError) as e:  # no scheduler there, or not an address
        hint = ""
        if scheduler.startswith("tls://") and security is None:
            hint = ("; a tls:// scheduler needs --tls-ca-file, --tls-cert and --tls-key "
                    "(docs/model.md#clusters)")
        raise ConfigError(f"cannot reach the Dask scheduler at {scheduler!r}: "
                          f"{str(e).splitlines()[0] if str(e) else type(e).__name__}"
                          f"{hint}") from None
    with client:
        source = iter(tasks)  # submitted as results come back: at most DASK_IN_FLIGHT at once
        running = as_completed([client.submit(_run_task, t, pure=False)
                                for t in itertools.islice(source, DASK_IN_FLIGHT)])
        for f in running:
            yield f.result()
            t = next(source, None)
            if t is not None:
                running.add(client.submit(_run_task, t, pure=False))


def run_study(
    study: Study,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    security=None,
    slots: int = 16,
    progress: Callable[[int, int], None] | None = None,
    on_results: Callable[[list[TrialResult]], None] | None = None,
) -> list[dict[str, str]]:
    """Run ``study`` into folder ``out`` and return the rows of its ``trials.csv``.

    Parameters
    ----------
    workers : int, optional
        Worker processes (default: all cores; 1 runs in this process).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:port``, ``tls://host:port``); overrides
        ``workers``. Whoever reaches a scheduler can run code on its workers: see
        docs/model.md#clusters.
    security : distributed.security.Security, optional
        Dask's TLS settings for the connection (:meth:`walker.simulation.cluster.ClusterTLS.security`).
    slots : int
        Paths per task, run in lockstep.
    progress : callable, optional
        Called as ``progress(done, total)`` after each task.
    on_results : callable, optional
        Called with each task's results after they are safely written (traces, live tables).
    """
    from walker.defaults import MAX_PATHS

    if not str(out).strip():  # Path("") is the current folder, which nobody means by it
        raise ConfigError("the output folder is an empty path")
    if not 1 <= study.paths <= MAX_PATHS:
        raise ConfigError(f"paths: expected 1 to {MAX_PATHS:,} paths per world, got {study.paths}")
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".walker-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise ConfigError(f"cannot write to output folder {out}: {e.strerror or e}") from None
    with _folder_lock(out):
        return _run_locked(study, out, workers=workers, scheduler=scheduler, security=security,
                           slots=slots, progress=progress, on_results=on_results)


def _run_locked(study: Study, out: Path, *, workers, scheduler, security, slots, progress,
                on_results) -> list[dict[str, str]]:
    bundles = _bundles(study)  # every file read once, here: hashed, checked and run alike
    _check_world_labels(study, bundles)
    _check_manifest(out, study, bundles)
    results = _ResultsFile(out / TRIALS_FILE)
    try:
        workers = workers or os.cpu_count() or 1
        # counted first (tasks are made again as they are run, so none is held in memory)
        n_tasks, n_split, total = _count(_tasks(study, results.done, slots, bundles))
        split = n_tasks < 2 * workers or bool(scheduler)  # too few to keep every worker busy
        tasks = _tasks(study, results.done, slots, bundles, split=split)
        if split:
            n_tasks = n_split
        if scheduler:
            stream = _dask(tasks, scheduler, security)
        elif workers == 1 or n_tasks <= 1:
            stream = _serial(tasks)
        else:
            stream = _pool(tasks, workers)
        if total and not scheduler:  # Dask workers compile on their own machines
            _warm_up(study, bundles, show=progress is not None)
        n = 0
        if progress:
            progress(0, total)
        for batch in stream:
            results.append(batch)
            n += len(batch)
            if on_results:
                on_results(batch)
            if progress:
                progress(n, total)
        results.canonicalise()
    finally:
        results.close()
    return read_trials(out / TRIALS_FILE)


def summary(rows: Sequence[dict[str, str]]) -> dict[str, dict[str, float]]:
    """Mean and median resets per (world, controller, users) over successful trials."""
    groups: dict[str, list[int]] = {}
    for r in rows:
        if r["status"] == "ok":
            n = int(r.get("users", 1))
            key = f"{r['world']} {r['controller']}" + (f", {n} users" if n > 1 else "")
            groups.setdefault(key, []).append(int(r["resets"]))
    return {
        k: {"n": len(v), "mean": float(np.mean(v)), "median": float(np.median(v))}
        for k, v in groups.items()
    }
