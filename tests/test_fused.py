"""The fused frame loop (walker.simulation.fused) gives the frame-by-frame loop's results exactly.

Every trials.csv column but the wall time must be equal, bit for bit, between
``SimOptions(fused=True)`` and ``SimOptions(fused=False)``: static worlds under the authors' rules
(Exp 1) and walker's whole-body rules, virtual moving obstacles (Exp 4) and a physical one,
moving obstacles wider than the body that hold its centre (a cart in the lab, buses in a virtual
street), several users in one room, one trial alone and several in lockstep.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from walker.analysis.bench import with_waypoints
from walker.controllers import make_controller
from walker.files.worldfile import bundled_world, load_world
from walker.observation import compiled_decide
from walker.resets import make_reset_policy
from walker.simulation.sim import BatchSimulation, SimOptions


def _rows(world, controller, *, paths, slots, fused, users=None, hull_check=False,
          arithmetic=None):
    ctrl = make_controller(controller)
    sim = BatchSimulation(world, ctrl, make_reset_policy(ctrl.default_reset), seed=0,
                          n_slots=slots, options=SimOptions(fused=fused, users=users,
                                                            hull_check=hull_check,
                                                            arithmetic=arithmetic))
    assert (sim._fused is not None) == fused
    rows = []
    for r in sim.run(range(paths)):
        row = r.row()
        row.pop("wall_time_s")
        rows.append(row)
    return sorted(rows, key=lambda row: (row["path"], row["user"]))


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        for k in x:
            vx, vy = x[k], y[k]
            if isinstance(vx, float) and np.isnan(vx):
                assert isinstance(vy, float) and np.isnan(vy), k
            else:
                assert vx == vy, (k, x["path"], x["user"], vx, vy)


@pytest.mark.parametrize("controller", ["vispoly", "arc", "apf", "s2c", "none"])
@pytest.mark.parametrize("name,slots,users,hull", [
    ("exp1", 1, None, False),
    ("exp1", 3, None, True),
    ("exp4", 2, None, False),
    ("pedestrian", 2, None, False),
    ("exp2", 1, 3, False),
    ("cart", 2, None, False),  # a body inside a moving obstacle wider than itself
    ("cart", 2, 2, False),
    ("bus", 2, None, False),  # ... a virtual one, passing at 15-20 m/s
])
def test_fused_equals_frame_by_frame(controller, name, slots, users, hull):
    world = load_world(bundled_world(name))
    if world.path.model == "waypoints":
        world = with_waypoints(world, 6)
    kw = dict(paths=3, slots=slots, users=users, hull_check=hull)
    fused = _rows(world, controller, fused=True, **kw)
    _same(fused, _rows(world, controller, fused=False, **kw))
    assert sum(r["resets"] for r in fused) > 0  # the comparison went through resets


def test_fused_in_the_authors_arithmetic():
    """Vis-Poly's float32 path runs fused; ARC's float32 kernel is called frame by frame."""
    world = with_waypoints(load_world(bundled_world("exp1")), 6)
    kw = dict(paths=2, slots=1, arithmetic="authors")
    _same(_rows(world, "vispoly", fused=True, **kw), _rows(world, "vispoly", fused=False, **kw))
    ctrl = make_controller("arc")
    sim = BatchSimulation(world, ctrl, make_reset_policy(ctrl.default_reset), seed=0, n_slots=1,
                          options=SimOptions(arithmetic="authors"))
    assert sim._fused is None


def test_fused_needs_a_compiled_controller_and_no_trace():
    world = with_waypoints(load_world(bundled_world("exp1")), 2)
    ctrl = make_controller("messinger_apf")
    sim = BatchSimulation(world, ctrl, make_reset_policy(ctrl.default_reset), seed=0, n_slots=1)
    assert sim._fused is None  # no compiled decision: decide() every frame

    class Tweaked(type(make_controller("arc"))):
        def decide(self, obs):
            return super().decide(obs)

    ctrl = Tweaked()
    sim = BatchSimulation(world, ctrl, make_reset_policy(ctrl.default_reset), seed=0, n_slots=1)
    assert sim._fused is None  # its own decide: the parent's compiled state would bypass it
    ctrl = make_controller("arc")
    sim = BatchSimulation(world, ctrl, make_reset_policy(ctrl.default_reset), seed=0, n_slots=1,
                          options=dataclasses.replace(SimOptions(), trace=True))
    assert sim._fused is None
    traced = next(iter(sim.run([0])))
    assert traced.trace is not None and len(traced.trace) == traced.frames


def test_compiled_decide_is_compiled_only():
    with pytest.raises(NotImplementedError):
        compiled_decide(None)


@pytest.mark.parametrize("controller", ["vispoly", "arc"])
def test_fused_in_a_big_virtual_world(controller):
    """A virtual world big enough for the visibility index: the fused loop finds the virtual
    clearance through the index's grid and still gives the frame-by-frame trials."""
    from walker.analysis.scaling import scaling_world
    from walker.defaults import INDEX_MIN_STATIC_EDGES

    exp1 = load_world(bundled_world("exp1"))
    world = with_waypoints(scaling_world(400, exp1.physical), 6)
    assert world.virtual.n_static_segs >= INDEX_MIN_STATIC_EDGES
    kw = dict(paths=2, slots=2)
    fused = _rows(world, controller, fused=True, **kw)
    _same(fused, _rows(world, controller, fused=False, **kw))
    assert sum(r["resets"] for r in fused) > 0


def test_borrowed_arrays_are_the_same_memory_and_leak_nothing():
    """run_frames works on borrowed views of its arrays (no reference counting): writes reach the
    caller's arrays, nested tuples included, and no reference is left behind."""
    import sys
    from typing import NamedTuple

    from numba import njit

    from walker.simulation.loop import _borrowed

    class Inner(NamedTuple):
        x: np.ndarray
        k: int

    class Outer(NamedTuple):
        a: np.ndarray
        inner: Inner

    @njit
    def touch(o, n):
        total = 0.0
        for _ in range(n):
            b = _borrowed(o)
            b.a[0] += 1.0
            b.inner.x[1] += b.inner.k
            total += b.a[1:].sum()  # a view of a borrowed array
        return total

    o = Outer(np.zeros(3), Inner(np.zeros(2), 2))
    before = (sys.getrefcount(o.a), sys.getrefcount(o.inner.x))
    touch(o, 1000)
    assert o.a[0] == 1000.0 and o.inner.x[1] == 2000.0
    assert (sys.getrefcount(o.a), sys.getrefcount(o.inner.x)) == before
