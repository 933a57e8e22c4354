"""The compiling line and wall_time_s without compilation (walker.simulation.compiling)."""

from __future__ import annotations

import io
import types

import numpy as np
import pytest
from numba import njit
from numba.core import event

from walker.simulation import compiling
from walker.simulation import sim as sim_module


def _fresh_kernel():
    @njit(cache=False)
    def add(a, b):
        return a + b

    return add


def test_a_compile_prints_the_line_once_and_a_warm_call_prints_nothing():
    add = _fresh_kernel()
    cold = io.StringIO()
    with compiling.progress_line(cold):
        assert add(1, 2) == 3
        assert add(3, 4) == 7  # compiled already: no second line
    text = cold.getvalue()
    assert text.count("compiling") == 1 and text.count("\n") == 1
    assert "first run only" in text and "1 kernel compiled" in text

    warm = io.StringIO()
    with compiling.progress_line(warm):
        assert add(5, 6) == 11
    assert warm.getvalue() == ""


def test_compile_seconds_counts_the_outermost_event_once():
    clock = [0.0]
    fake = types.SimpleNamespace(perf_counter=lambda: clock[0])
    before = compiling.compile_seconds()
    mp = pytest.MonkeyPatch()
    mp.setattr(compiling, "time", fake)
    try:
        base = compiling.compile_seconds()
        with event.trigger_event("numba:compile", data={}):
            clock[0] += 2.0
            with event.trigger_event("numba:compile", data={}):  # a callee, inside
                clock[0] += 3.0
        assert compiling.compile_seconds() - base == 5.0
    finally:
        mp.undo()
    assert compiling.compile_seconds() >= before


def _run_trial(monkeypatch, compile_in_advance: float) -> tuple[list[float], float]:
    """Path 0 of exp1 with vispoly on a fake clock: 1 s per advance, plus a fake compilation of
    ``compile_in_advance`` seconds inside the first advance (a numba:compile event)."""
    from walker.files.worldfile import load_world
    from walker.simulation.experiment import ControllerSpec

    clock = [0.0]
    fake = types.SimpleNamespace(perf_counter=lambda: clock[0])
    monkeypatch.setattr(compiling, "time", fake)
    monkeypatch.setattr(sim_module, "time", fake)
    world = load_world("worlds/exp1.yaml")
    controller, policy = ControllerSpec(name="vispoly").build(world)
    sim = sim_module.BatchSimulation(world, controller, policy, seed=1, n_slots=1)
    real = sim.advance
    calls = [0]

    def advance():
        calls[0] += 1
        if calls[0] == 1 and compile_in_advance:
            with event.trigger_event("numba:compile", data={}):
                clock[0] += compile_in_advance
        clock[0] += 1.0
        return real()

    sim.advance = advance
    results = list(sim.run_trials([sim.generate(0)]))
    return [r.wall_time_s for r in results], float(calls[0])


def test_wall_time_excludes_compilation(monkeypatch):
    compile_free, advances = _run_trial(monkeypatch, 0.0)
    with_compile, _ = _run_trial(monkeypatch, 1000.0)
    assert compile_free == [advances]  # the fake clock: one second per advance
    assert with_compile == compile_free  # the 1,000 s compiling are not the trial's


def test_warm_up_skips_a_cached_study(capsys):
    from walker.files.worldfile import load_world
    from walker.simulation import loop as F
    from walker.simulation.experiment import ControllerSpec
    from walker.simulation.sim import SimOptions

    world = load_world("worlds/exp1.yaml")

    def job():
        controller, policy = ControllerSpec(name="vispoly").build(world)
        return [("vispoly", sim_module.BatchSimulation(world, controller, policy, seed=1,
                                                        n_slots=1, options=SimOptions(users=1)))]

    compiling.warm_up(job())  # compiles (or loads) once
    sim = job()[0][1]
    assert compiling.is_cached(F.run_frames, sim.fused_arguments()) is True
    out = io.StringIO()
    with compiling.progress_line(out):
        assert compiling.warm_up(job()) is False  # nothing compiled the second time
    assert out.getvalue() == ""
    assert np.isfinite(compiling.compile_seconds())


def test_a_none_switch_is_pruned_at_compile_time():
    """What the kernels' None switches rely on (walker.geometry.visindex.EngineIndex): numba
    does not compile the branch ``if use is not None`` for a None-typed argument, also inside an
    inlined function called with that argument itself."""

    @njit(cache=False)
    def heavy(x):
        return x + 1.0

    @njit(cache=False, inline="always")
    def switch(x, use):
        if use is not None and use:
            return heavy(x)
        return x

    @njit(cache=False)
    def kernel(x, use):
        return switch(x, use)

    with event.install_recorder("numba:compile") as rec:
        assert kernel(1.0, None) == 1.0
    names = {ev.data["dispatcher"].py_func.__name__ for _, ev in rec.buffer}
    assert "kernel" in names and "heavy" not in names
    assert kernel(1.0, True) == 2.0 and kernel(1.0, False) == 1.0


def test_exp1_hands_the_fused_loop_none_switches():
    """exp1 (small worlds, float64): the index's and the float32 switches are None, so its
    first run compiles neither (docs/model.md#compilation)."""
    from walker.files.worldfile import load_world
    from walker.simulation.experiment import ControllerSpec
    from walker.simulation.sim import SimOptions

    world = load_world("worlds/exp1.yaml")
    controller, policy = ControllerSpec(name="vispoly").build(world)
    sim = sim_module.BatchSimulation(world, controller, policy, seed=1, n_slots=1,
                                     options=SimOptions(users=1))
    cstate, _, pm, vm, consts = sim.fused_arguments()[:5]
    assert pm.use_index is None and vm.use_index is None
    assert consts.authors is None and consts.tracked is None
    assert cstate.puse is None and cstate.vuse is None and cstate.f32 is None
