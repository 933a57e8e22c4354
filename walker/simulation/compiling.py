"""Compilation of the numba kernels: how long it took, a progress line, and a warm-up.

walker's kernels are compiled by numba on their first call and cached on disk
(``cache=True``: ``__pycache__`` beside the sources, or ``NUMBA_CACHE_DIR``); a fresh install
compiles them on its first run, about a minute on two cores, and later runs load them in a
second (docs/model.md#compilation). This module

* counts numba's compilations in this process (its ``numba:compile`` events, which fire only
  when a kernel is compiled, not when it is loaded from the cache): :func:`compile_seconds` is
  the time spent compiling so far, which :class:`walker.simulation.sim.BatchSimulation` takes out
  of a trial's ``wall_time_s``;
* while :func:`progress_line` is active, tells on one line of stderr that kernels are being
  compiled (first run only) and how many so far;
* :func:`warm_up` compiles a study's kernels before its trials start, in the running process
  (so that worker processes find them compiled instead of each compiling them at once). It
  runs only when the fused loop of a study is not in the cache yet.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import TextIO

from numba.core import event

__all__ = ["compile_seconds", "compiled_count", "progress_line", "warm_up", "is_cached"]


class _Monitor(event.Listener):
    """Sums the outermost ``numba:compile`` events (a kernel compiles its callees inside its own
    event: only the outermost one is counted, once) and counts every kernel compiled."""

    def __init__(self) -> None:
        self.depth = 0
        self.started = 0.0
        self.seconds = 0.0
        self.kernels = 0
        self.line: _Line | None = None

    def on_start(self, ev) -> None:
        if self.depth == 0:
            self.started = time.perf_counter()
        self.depth += 1
        if self.line is not None:
            self.line.kernel_started()

    def on_end(self, ev) -> None:
        self.depth -= 1
        self.kernels += 1
        if self.depth == 0:
            self.seconds += time.perf_counter() - self.started
        if self.line is not None:
            self.line.kernel_done(self.kernels)


_MONITOR = _Monitor()
event.register("numba:compile", _MONITOR)


def compile_seconds() -> float:
    """Seconds this process has spent compiling kernels so far (monotone), including a
    compilation still under way."""
    m = _MONITOR
    running = time.perf_counter() - m.started if m.depth else 0.0
    return m.seconds + running


def compiled_count() -> int:
    """Kernels (signatures) compiled in this process so far."""
    return _MONITOR.kernels


class _Line:
    """The one line on ``stream``: printed when the first kernel compiles, kept up to date in
    place on a terminal, ended with the count and the time."""

    MESSAGE = "walker: compiling the simulation's kernels (first run only, cached for later runs)"

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self.shown = False
        self.t0 = 0.0
        self.first = 0
        self.last_draw = 0.0
        self.step = ""

    def kernel_started(self) -> None:
        if not self.shown:
            self.shown = True
            self.t0 = time.perf_counter()
            self.first = _MONITOR.kernels
            self._write(self.MESSAGE + (":" if self.tty else " ..."))

    def kernel_done(self, total: int) -> None:
        now = time.perf_counter()
        if self.tty and now - self.last_draw > 0.2:
            self.last_draw = now
            self._write(f"\r{self.MESSAGE}: {total - self.first} kernels, {now - self.t0:.0f} s"
                        f"{self.step}\x1b[K")

    def finish(self) -> None:
        if self.shown:
            n = _MONITOR.kernels - self.first
            took = time.perf_counter() - self.t0
            lead = f"\r{self.MESSAGE}: " if self.tty else " "
            self._write(f"{lead}{n} kernel{'' if n == 1 else 's'} compiled in {took:.0f} s"
                        f"{chr(27) + '[K' if self.tty else ''}\n")

    def _write(self, text: str) -> None:
        try:
            self.stream.write(text)
            self.stream.flush()
        except (OSError, ValueError):  # a closed stream must not fail the run
            pass


@contextmanager
def progress_line(stream: TextIO | None = None) -> Iterator[None]:
    """While active, the first kernel compiled in this process prints the compiling line on
    ``stream`` (stderr), which ends when the block does. Nothing is printed if nothing compiles
    (a warm cache)."""
    if _MONITOR.line is not None or threading.current_thread() is not threading.main_thread():
        yield  # nested, or another thread: the outer line speaks
        return
    line = _MONITOR.line = _Line(stream or sys.stderr)
    try:
        yield
    finally:
        _MONITOR.line = None
        line.finish()


@contextmanager
def _step(text: str) -> Iterator[None]:
    line = _MONITOR.line
    if line is not None:
        line.step = f" ({text})"
    try:
        yield
    finally:
        if line is not None:
            line.step = ""


# --- the cache ---------------------------------------------------------------------------------
def is_cached(dispatcher, args: Sequence) -> bool | None:
    """Whether numba's disk cache (or this process) holds ``dispatcher`` compiled for the types
    of ``args``; ``None`` if that cannot be told (numba's cache internals changed)."""
    from numba import typeof

    try:
        sig = tuple(typeof(a) for a in args)
        if sig in dispatcher.overloads:
            return True
        cache = dispatcher._cache
        key = cache._index_key(sig, dispatcher.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:  # noqa: BLE001 - an internal API: unknown, never an error
        return None


# --- the warm-up ---------------------------------------------------------------------------------
def warm_up(sims: Sequence[tuple[str, object]]) -> bool:
    """Compile what the trials of ``sims`` need, before they run: ``(label, BatchSimulation)``
    pairs, one per world × controller × users of a study. Returns whether anything had to be
    compiled.

    A simulation whose fused loop is already in the cache is skipped (the warm path costs
    building one simulation each). Otherwise this process compiles the fused loop (the
    controller's kernels with it), then walks path 0 (results discarded) to load or compile
    whatever else a trial calls (path generator, reset policy). The trials run afterwards
    compute exactly what they would have: the warm-up only fills numba's cache and this
    process's compiled code. Worker processes started afterwards are forked with it.
    """
    from walker.simulation import loop as F

    before = compiled_count()
    for k, (name, sim) in enumerate(sims):
        args = sim.fused_arguments()
        if args is None or is_cached(F.run_frames, args) is not False:
            continue  # cached (or no fused loop, or unknown): the trials load what they need
        label = f"{name}, {k + 1} of {len(sims)}" if len(sims) > 1 else name
        with _step(f"{label}: the fused frame loop"):
            F.run_frames.compile(tuple(_typeof(a) for a in args))
        with _step(f"{label}: a trial"):
            for _ in sim.run_trials([sim.generate(0)]):
                pass
    return compiled_count() > before


def _typeof(a):
    from numba import typeof

    return typeof(a)
