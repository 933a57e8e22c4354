"""Benchmarks behind ``walker bench``: frames per second of the whole loop, µs per visibility query,
user-frames per second with several users in one room, and how both scale with the size of the
world (:mod:`walker.analysis.scaling`).

Timing is measured here and in ``scripts/``, never asserted in tests. Every figure is the median of
``repeats`` runs in this one process (one core), after a warm-up that compiles the kernels.
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numba import njit

from walker.analysis.livebench import rss_mb
from walker.geometry.visibility import visibility_kernel_ws
from walker.paths import sample_point, trial_streams
from walker.resets import make_reset_policy
from walker.simulation.sim import BatchSimulation, SimOptions
from walker.world import World

__all__ = ["BenchRow", "BenchSettings", "ROWS", "USERS", "USERS_CONTROLLERS", "bench_frames", "bench_users",
           "bench_visibility", "run_benchmarks", "format_rows"]

ROWS = ("frames", "trial", "visibility", "memory", "paper", "users", "scaling", "live")
"""The groups of rows of ``walker bench`` (``--rows``)."""

USERS = (1, 2, 4, 8)
"""Numbers of users of the user-frames/s rows."""

USERS_CONTROLLERS = ("vispoly", "arc")
"""Controllers of the user-frames/s rows."""

AUTHORS_FRAMES_PER_S = {"vispoly": 29_000, "arc": 59_000}
"""The authors' C++ simulator (github.com/pasumi/pasumi, built -O3, one core, Exp 1, 10
paths), frames/s measured on walker's 2-core development machine: Vis-Poly 28.4–29.5k, ARC
55.8–63.0k. The frames/s targets are multiples of these."""

FRAMES_TARGETS = {1: {"vispoly": 45_000, "arc": 90_000},
                  16: {"vispoly": 150_000, "arc": 300_000}}
"""frames/s targets by slots in lockstep: one trial alone 1.5× the authors' C++, a batch of 16
5× it."""

@dataclass(frozen=True, slots=True)
class BenchRow:
    measure: str
    value: float
    unit: str
    target: str = ""
    detail: str = ""


def _world(name: str) -> World:
    from walker.files.worldfile import bundled_world, load_world

    return load_world(bundled_world(name))


def bench_frames(world: World, controller: str, *, paths: int = 16, slots: int = 16,
                 repeats: int = 3, seed: int = 0) -> tuple[float, int]:
    """Median frames/s of ``paths`` full trials (reset frames included) in lockstep batches.

    Path generation is excluded: the trials' paths are generated before the clock starts.
    Returns ``(frames_per_s, frames)``.
    """
    from walker.controllers import make_controller

    def once(n_paths: int) -> tuple[float, int]:
        ctrl = make_controller(controller)
        sim = BatchSimulation(world, ctrl, make_reset_policy(ctrl.default_reset), seed=seed,
                              n_slots=min(slots, n_paths))
        frames = 0
        t = 0.0
        # Paths are generated when a slot is (re)filled; time only the stepping.
        gen = sim.run(range(n_paths))
        t0 = time.perf_counter()
        for r in gen:
            frames += r.frames
        t = time.perf_counter() - t0 - _generation_time(sim)
        return frames / t, frames

    once(1)  # warm-up: compile
    runs = [once(paths) for _ in range(repeats)]
    return statistics.median(r[0] for r in runs), runs[0][1]


def with_waypoints(world: World, waypoints: int | None) -> World:
    """``world`` with paths of ``waypoints`` waypoints (None: unchanged; waypoint paths only)."""
    if waypoints is None:
        return world
    if world.path.model != "waypoints":
        raise ValueError(f"{world.label}: waypoints apply to the 'waypoints' path model, not "
                         f"{world.path.model!r}")
    params = MappingProxyType({**world.path.params, "waypoints": int(waypoints)})
    return dataclasses.replace(world, path=dataclasses.replace(world.path, params=params))


def bench_users(world: World, controller: str, users: int, *, paths: int = 16, slots: int = 16,
                repeats: int = 3, seed: int = 0) -> tuple[float, int, int]:
    """Median user-frames/s of ``paths`` trials of ``users`` users each (docs/model.md#users).

    User-frames are the frames summed over the users of every trial (a user who has finished
    adds no more). ``slots`` trials run in lockstep, as in :func:`bench_frames`, so a batch has
    ``slots × users`` user slots. Path generation is excluded. Returns ``(user_frames_per_s,
    user_frames, trials_in_lockstep)``.
    """
    from walker.controllers import make_controller

    lockstep = min(slots, paths)

    def once(w: World, n_paths: int) -> tuple[float, int]:
        ctrl = make_controller(controller)
        sim = BatchSimulation(w, ctrl, make_reset_policy(ctrl.default_reset), seed=seed,
                              n_slots=min(lockstep, n_paths), options=SimOptions(users=users))
        frames = 0
        gen = sim.run(range(n_paths))
        t0 = time.perf_counter()
        for r in gen:
            frames += r.frames
        return frames / (time.perf_counter() - t0 - _generation_time(sim)), frames

    once(with_waypoints(world, 2) if world.path.model == "waypoints" else world, 1)  # compile
    runs = [once(world, paths) for _ in range(repeats)]
    return statistics.median(r[0] for r in runs), runs[0][1], lockstep


def _generation_time(sim: BatchSimulation) -> float:
    return getattr(sim, "generation_time_s", 0.0)


def bench_visibility(world: World, which: str, *, queries: int = 2000, repeats: int = 5,
                     seed: int = 0) -> tuple[float, float]:
    """Median µs per visibility polygon at random legal points: ``(public API, kernel loop)``."""
    from walker.geometry import visibility as vis

    env = world.physical if which == "physical" else world.virtual
    rng = trial_streams(seed, 0).physical
    pts = np.array([sample_point(env, rng, clearance_m=0.05) for _ in range(queries)])
    vis.visibility_polygon(env, pts[0])  # warm-up
    api = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for p in pts:
            vis.visibility_polygon(env, p)
        api.append((time.perf_counter() - t0) / len(pts) * 1e6)
    fw, iw = vis.visibility_workspace(env.n_segs, env.n_static_segs)
    out = np.empty((vis.max_vertices(env.n_segs, env.n_static_segs), 2))
    segs = np.ascontiguousarray(env.segs)
    _kernel_loop(pts[:2], segs, env.n_segs, env.n_static_segs, out, fw, iw)  # compile
    kernel = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _kernel_loop(pts, segs, env.n_segs, env.n_static_segs, out, fw, iw)
        kernel.append((time.perf_counter() - t0) / len(pts) * 1e6)
    return statistics.median(api), statistics.median(kernel)


@njit(cache=True)
def _kernel_loop(pts, segs, n, n_static, out, fw, iw) -> int:
    """The visibility kernel as the controllers call it: compiled, caller-owned scratch."""
    total = 0
    for i in range(pts.shape[0]):
        total += visibility_kernel_ws(pts[i, 0], pts[i, 1], segs, n, n_static, out, fw, iw)
    return total


def bench_memory(world: World, controller: str = "arc", *, paths: int = 1000,
                 slots: int = 16) -> tuple[float, float, int]:
    """RSS after the first ``slots`` trials and after ``paths`` trials: ``(MB, MB, frames)``."""
    from walker.controllers import make_controller

    ctrl = make_controller(controller)
    sim = BatchSimulation(world, ctrl, make_reset_policy(ctrl.default_reset), seed=0,
                          n_slots=slots)
    first = last = 0.0
    frames = 0
    for i, r in enumerate(sim.run(range(paths)), start=1):
        frames += r.frames
        if i == slots:
            first = rss_mb()
    last = rss_mb()
    return first, last, frames


def bench_paper(paths: int, workers: int = 2) -> float:
    """Wall seconds of ``walker paper --paths paths --workers workers`` in a fresh process."""
    import subprocess
    import sys
    import tempfile

    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "walker.cli", "paper", "--paths", str(paths),
                        "--workers", str(workers), "--out", out], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.perf_counter() - t0


@dataclass(frozen=True, slots=True, kw_only=True)
class BenchSettings:
    """What :func:`run_benchmarks` measures, and how much: the options of ``walker bench``.

    The groups ``rows`` of :data:`ROWS` (default: all; ``paper_paths=0`` skips the whole-paper
    row too).

    The ``frames`` group has frames/s of ``paths`` trials of each controller, ``slots`` in
    lockstep; the ``trial`` group frames/s of ``trial_paths`` trials one at a time (one slot) for
    the controllers with one-trial targets (:data:`FRAMES_TARGETS`); ``memory`` the growth of the
    resident size over ``memory_paths`` trials; ``paper`` the wall time of ``walker paper
    --paths paper_paths``; every timing is the median of ``repeats``.

    The ``users`` group has one row per controller of ``users_controllers`` (default:
    :data:`USERS_CONTROLLERS`, or ``controllers`` if given) per number of users in ``users``:
    user-frames/s of ``paths`` trials in the Exp 2 room, ``slots`` of them in lockstep
    (:func:`bench_users`); ``waypoints`` shortens their paths (default: the world's).

    The ``scaling`` group (:mod:`walker.analysis.scaling`) has, per generated office floor and city
    block of ``edges`` static edges (default :data:`~walker.analysis.scaling.SCALING_EDGES`), µs
    per visibility polygon of the old sweep and of the index side by side (``queries`` random
    observers) with the ray casts of both in the detail, and Vis-Poly frames/s of ``paths``
    trials (``slots`` in lockstep, ``waypoints`` per path if given) in worlds whose virtual
    environment is a generated city block of ``frames_edges`` edges (default
    :data:`~walker.analysis.scaling.FRAMES_EDGES`) and whose physical room is Exp 1's; ``plot``
    writes the figure of both (:func:`~walker.analysis.scaling.plot_scaling`).

    The sequences are kept as tuples.
    """

    controllers: Sequence[str] | None = None
    """Controllers of the frames/s rows (default: the bundled vispoly, arc, apf, s2c and none)."""
    paths: int = 16
    slots: int = 16
    repeats: int = 3
    trial_paths: int = 4
    memory_paths: int = 1000
    paper_paths: int = 10
    rows: Sequence[str] | None = None
    users: Sequence[int] = USERS
    users_controllers: Sequence[str] | None = None
    waypoints: int | None = None
    edges: Sequence[int] | None = None
    frames_edges: Sequence[int] | None = None
    queries: int = 2000
    live_users: Sequence[int] = (1, 4, 8)
    """Users of the ``live`` rows (:func:`walker.analysis.livebench.bench_live`): ARC in the
    Exp 2 room at 90 Hz, one row per number."""
    live_seconds: float = 10.0
    plot: str | os.PathLike | None = None

    def __post_init__(self) -> None:
        for name in ("controllers", "rows", "users", "users_controllers", "edges", "frames_edges"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, tuple(value))


def run_benchmarks(settings: BenchSettings | None = None) -> list[BenchRow]:
    """The rows of ``walker bench``'s speed table, as ``settings`` asks (default:
    :class:`BenchSettings`' defaults, every group)."""
    from walker.controllers import CONTROLLERS

    s = BenchSettings() if settings is None else settings

    wanted = set(ROWS if s.rows is None else s.rows)
    unknown = wanted - set(ROWS)
    if unknown:
        raise ValueError(f"unknown bench rows {sorted(unknown)}; expected some of {', '.join(ROWS)}")
    targets = {k: f"≥ {v:,}" for k, v in FRAMES_TARGETS.get(s.slots, {}).items()}
    exp1 = _world("exp1")
    out = []
    names = s.controllers or [c for c in ("vispoly", "arc", "apf", "s2c", "none") if c in CONTROLLERS]
    if "frames" in wanted:
        for name in names:
            fps, frames = bench_frames(exp1, name, paths=s.paths, slots=s.slots, repeats=s.repeats)
            out.append(BenchRow(f"{name} frames/s, exp1, one core", fps, "frames/s",
                                targets.get(name, ""),
                                f"{frames} frames, {s.paths} paths, {s.slots} slots"))
    if "trial" in wanted:  # what render, plot and a Python user stepping one simulation get
        for name, target in FRAMES_TARGETS[1].items():
            if s.controllers and name not in s.controllers or name not in CONTROLLERS:
                continue
            fps, frames = bench_frames(exp1, name, paths=s.trial_paths, slots=1, repeats=s.repeats)
            out.append(BenchRow(f"{name} frames/s, exp1, one trial alone", fps, "frames/s",
                                f"≥ {target:,}", f"{frames} frames, {s.trial_paths} paths, 1 slot"))
    try:
        import walker.geometry.visibility  # noqa: F401
    except ImportError:
        return out
    exp2 = _world("exp2")
    if "visibility" in wanted:
        for world, which, label, target in (
            (exp1, "physical", "exp1 physical room (20 edges)", "≤ 10"),
            (exp1, "virtual", "exp1 virtual room (28 edges)", ""),
            (exp2, "virtual", "exp2 virtual room (46 edges)", "≤ 25"),
        ):
            api, kernel = bench_visibility(world, which)
            out.append(BenchRow(f"visibility polygon, {label}", api, "µs/query", target,
                                f"public API; compiled loop {kernel:.2f} µs/query"))
    if "memory" in wanted:
        first, last, frames = bench_memory(exp1, paths=s.memory_paths, slots=s.slots)
        out.append(BenchRow(f"memory growth, {s.memory_paths}-path arc run", last - first, "MB",
                            "flat", f"RSS {first:.1f} MB after {s.slots} paths, {last:.1f} MB "
                                    f"after {s.memory_paths} ({frames} frames)"))
    if "users" in wanted:
        world = with_waypoints(exp2, s.waypoints)
        legs = "" if s.waypoints is None else f", {s.waypoints}-waypoint paths"
        for name in s.users_controllers or s.controllers or USERS_CONTROLLERS:
            for n in s.users:
                fps, frames, lockstep = bench_users(world, name, n, paths=s.paths, slots=s.slots,
                                                    repeats=s.repeats)
                out.append(BenchRow(
                    f"{name} user-frames/s with {n} user{'s' if n > 1 else ''}, exp2 physical "
                    "room, one core", fps, "user-frames/s", "",
                    f"{frames} user-frames, {s.paths} trials × {n}{legs}; {lockstep} trials in "
                    f"lockstep ({lockstep * n} user slots)"))
    if "scaling" in wanted:
        out += _scaling_rows(exp1, s)
    if "live" in wanted:
        out += _live_rows(exp2, s)
    if "paper" in wanted and s.paper_paths:
        wall = bench_paper(s.paper_paths)
        out.append(BenchRow(f"walker paper --paths {s.paper_paths}, 2 workers", wall / 60, "min",
                            "≤ 1.5 (100 paths)", f"{wall:.0f} s wall, 4 experiments × 4 "
                                                "controllers"))
    return out


def _live_rows(exp2: World, s: BenchSettings) -> list[BenchRow]:
    from walker.analysis.livebench import bench_live

    out = []
    for n in s.live_users:
        t = bench_live(exp2, "arc", n, seconds=s.live_seconds)
        who = f"{n} user{'s' if n > 1 else ''} at 90 Hz, arc, exp2 room"
        out.append(BenchRow(f"live decision time p99, {who}", t.decision_p99_ms, "ms",
                            "≤ 1 (4 users)", f"p50 {t.decision_p50_ms:.2f} ms, {t.frames} frames"))
        out.append(BenchRow(
            f"live round trip p99, {who}", t.rtt_p99_ms, "ms", "≤ 3 (4 users)",
            f"p50 {t.rtt_p50_ms:.2f} ms; {t.late} of {t.answers} answers later than a frame; "
            f"server RSS {t.rss_start_mb:.1f} → {t.rss_end_mb:.1f} MB over {s.live_seconds:g} s"))
    return out


def _scaling_rows(exp1: World, s: BenchSettings) -> list[BenchRow]:
    from walker.analysis import scaling as sc

    out = []
    timings = []
    for kind in sc.KINDS:
        for e in sc.SCALING_EDGES if s.edges is None else s.edges:
            t = sc.bench_queries(kind, e, queries=s.queries, repeats=s.repeats)
            timings.append(t)
            where = f"{kind} {'floor' if kind == 'office' else 'block'}, {e:,} edges"
            out.append(BenchRow(f"visibility query, {where}, old sweep", t.sweep_us, "µs/query",
                                "", f"ray cast {t.ray_us:.2f} µs/query"))
            out.append(BenchRow(
                f"visibility query, {where}, new index", t.index_us, "µs/query",
                "≤ 10" if e == 10000 else "",
                f"{t.sweep_us / t.index_us:.1f}x the sweep; ray cast {t.index_ray_us:.2f} µs; "
                f"{t.ring_vertices:.0f} ring vertices, {t.triangles} triangles, build "
                f"{t.build_s:.2f} s"))
    frames = []
    for e in sc.FRAMES_EDGES if s.frames_edges is None else s.frames_edges:
        world = with_waypoints(sc.scaling_world(e, exp1.physical), s.waypoints)
        fps, n_frames = bench_frames(world, "vispoly", paths=s.paths, slots=s.slots, repeats=s.repeats)
        frames.append((world.virtual.n_static_segs, fps))
        out.append(BenchRow(f"vispoly frames/s, {e:,}-edge virtual city block, exp1 physical "
                            "room, one core", fps, "frames/s", "≥ 50,000" if e == 10000 else "",
                            f"{n_frames} frames, {s.paths} paths, {s.slots} slots"))
    if s.plot is not None:
        sc.plot_scaling(timings, frames, s.plot)
    return out


def format_rows(rows: Sequence[BenchRow]) -> str:
    """A plain-text table."""
    head = ("measure", "value", "unit", "target", "detail")
    body = [(r.measure, f"{r.value:,.1f}" if r.value < 100 else f"{r.value:,.0f}", r.unit,
             r.target, r.detail) for r in rows]
    widths = [max(len(str(x)) for x in col) for col in zip(head, *body, strict=True)]
    line = lambda cells: "  ".join(str(c).ljust(w) for c, w in zip(cells, widths, strict=True))  # noqa: E731
    return "\n".join([line(head), line(["-" * w for w in widths]), *map(line, body)])
