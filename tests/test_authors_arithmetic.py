"""``simulation.arithmetic: authors`` breaks exact ties as the authors' float32 does
(docs/model.md#arithmetic): hand-made ties for R2FD and Vis-Poly, the float32 kernels against an
independent numpy-float32 reading of the authors' formulas, and the default left alone."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import AUTHORS_SETTINGS, box, env, make_world

from walker.errors import ConfigError
from walker.geometry.float32 import (
    r2fd_directions_f32,
    ray_distance_f32,
    triangle_area_f32,
    virtual_turn_f32,
    walls_f32,
)
from walker.geometry.visibility import SLICE_COLUMNS, slices_kernel, visibility_polygon
from walker.observation import Observation
from walker.resets import make_reset_policy
from walker.types import SimulationRules

F = np.float32


def _world(physical, virtual, arithmetic: str):
    settings = dict(AUTHORS_SETTINGS)
    settings["rules"] = dataclasses.replace(settings["rules"], arithmetic=arithmetic)
    return make_world(physical, virtual, settings=settings)


def test_default_is_float64():
    assert SimulationRules().arithmetic == "float64" and not SimulationRules().authors_arithmetic


# --- R2FD: two directions hit the walls of a symmetric room at the same distance ----------------------
def _r2fd_choice(arithmetic: str) -> np.ndarray:
    """A user 0.6 m from the left wall of a 10×10 m room, facing it; the virtual ray ahead is 5.3 m.
    The best directions are 72° and 288°, whose rays hit the top and the bottom wall at
    5/sin(72°) = 5.2573 m: an exact tie."""
    w = _world(env(box(-5, -5, 5, 5).tolist()), env([[-10, -10], [5.3, -10], [5.3, 10], [-10, 10]]),
               arithmetic)
    policy = make_reset_policy("r2fd")
    policy.bind(w, 1)
    obs = Observation.single(w, (-4.4, 0.0, math.pi), (0.0, 0.0, 0.0))
    return policy.directions(obs, np.array([0]))[0]


def test_r2fd_tie_goes_the_authors_way():
    # the authors' float32: directions k = 4 and 16 are not mirror images ...
    d = r2fd_directions_f32()
    assert d[4, 0] != d[16, 0] and d[4, 1] != -d[16, 1]
    # ... so their distances differ; recomputed here with numpy float32, the authors' formulas:
    # top wall (5, 5) -> (-5, 5): t = cross(s2 − s1, o − s1) / ((s2 − s1)·(−d_y, d_x))
    def t(dx, dy, s1, s2):
        p1 = (F(F(-4.4) - F(s1[0])), F(F(0.0) - F(s1[1])))
        p2 = (F(F(s2[0]) - F(s1[0])), F(F(s2[1]) - F(s1[1])))
        den = F(F(p2[0] * -dy) + F(p2[1] * dx))
        return F(F(F(p2[0] * p1[1]) - F(p2[1] * p1[0])) / den)
    t4 = t(d[4, 0], d[4, 1], (5, 5), (-5, 5))
    t16 = t(d[16, 0], d[16, 1], (-5, -5), (5, -5))
    dv = F(F(5.3) - F(0.0))
    loss4, loss16 = abs(F(t4 - dv)), abs(F(t16 - dv))
    assert loss16 < loss4  # the authors turn the user toward 288°
    got = _r2fd_choice("authors")
    assert tuple(got) == (float(d[16, 0]), float(d[16, 1]))
    # walker's float64 directions are mirror images to the last bit but one: 72° wins there
    got64 = _r2fd_choice("float64")
    assert math.degrees(math.atan2(got64[1], got64[0])) == pytest.approx(72.0)


def test_ray_distance_f32_is_their_formula():
    walls = walls_f32(box(-5, -5, 5, 5), [])
    d = r2fd_directions_f32()
    for k in (0, 3, 4, 16, 19):
        got = ray_distance_f32(F(-4.4), F(0.0), d[k, 0], d[k, 1], walls, len(walls))
        exact = min(t for t in (
            (5 - -4.4) / float(d[k, 0]) if d[k, 0] > 0 else math.inf,
            5 / float(d[k, 1]) if d[k, 1] > 0 else math.inf,
            -5 / float(d[k, 1]) if d[k, 1] < 0 else math.inf))
        assert got == pytest.approx(exact, rel=1e-6) and isinstance(got, float)


# --- Vis-Poly: two physical slices of exactly equal area ----------------------------------------------
def _physical_rows(world, px, py, heading, f32: bool):
    from walker.controllers import vispoly as V

    ring = np.ascontiguousarray(visibility_polygon(world.physical, (px, py)))
    rows = np.empty((len(ring) + 2, SLICE_COLUMNS))
    m = slices_kernel(ring, len(ring), px, py, heading, 0, 0, math.radians(1.0), rows)
    if f32:
        V._slices_f32(rows, m, px, py, heading)
    return rows, m


def test_vispoly_equal_area_slices_go_the_authors_way():
    """From (−0.8, −0.3) the x = 2 faces of two 1×1 m boxes span slices of area 1.4 m² each (one
    half times 2.8 times 1); float64 computes them equal, the authors' float32 does not."""
    from walker.controllers import vispoly as V

    world = make_world(env(box(-5, -5, 5, 5).tolist(), [box(2, 1, 3, 2), box(2, -2, 3, -1)]),
                       env(box(-10, -10, 10, 10).tolist()))
    px, py = -0.8, -0.3
    prm = V.VisPolyParams.of(V.VisPoly().params)._replace(curvature_f32_rad_per_s=0.1)
    virt = np.zeros((1, SLICE_COLUMNS))
    virt[0, V._AREA] = float(F(1.399))
    virt[0, V._LENGTH] = 1.0
    res = np.zeros(V._N_R)
    turn = np.array([0.0, 0.0, 0.1])

    def face_rows(rows, m):
        return [r for r in range(m) if rows[r, 0] == 2.0 and rows[r, 2] == 2.0]

    rows64, m64 = _physical_rows(world, px, py, 0.0, False)
    faces = face_rows(rows64, m64)
    assert len(faces) == 2 and rows64[faces[0], V._AREA] == rows64[faces[1], V._AREA]
    V.decide_frame(rows64, m64, virt, 1, 0.0, 0.0, turn, prm, res)
    assert int(res[V._R_PHYS]) == faces[0]  # a tie: the first in offset order
    rows32, m32 = _physical_rows(world, px, py, 0.0, True)
    faces32 = face_rows(rows32, m32)
    # the authors' area: (fl(p1x·p2y) − fl(p2x·p1y))·0.5 of float32 observer-centred vertices
    areas = {}
    for r in faces32:
        p1 = (F(F(rows32[r, 0]) - F(px)), F(F(rows32[r, 1]) - F(py)))
        p2 = (F(F(rows32[r, 2]) - F(px)), F(F(rows32[r, 3]) - F(py)))
        areas[r] = F(F(F(p1[0] * p2[1]) - F(p2[0] * p1[1])) * F(0.5))
        assert rows32[r, V._AREA] == areas[r] == triangle_area_f32(*p1, *p2)
    assert len(set(areas.values())) == 2
    expected = min(faces32, key=lambda r: (abs(F(F(virt[0, V._AREA]) - areas[r])), r))
    V.decide_frame_f32(rows32, m32, virt, 1, px, py, 0.0, turn, prm, res)
    assert int(res[V._R_PHYS]) == expected
    # ... which is the other face than float64's
    assert tuple(rows32[expected, :4]) != tuple(rows64[faces[0], :4])


def test_vispoly_authors_arithmetic_needs_the_authors_options():
    from walker.controllers import make_controller

    w = _world(env(box(-5, -5, 5, 5).tolist()), env(box(-8, -8, 8, 8).tolist()), "authors")
    make_controller("vispoly").bind(w, 1)
    with pytest.raises(ConfigError, match="bisector"):
        make_controller("vispoly", bisector="angular").bind(w, 1)


# --- the frame loop ----------------------------------------------------------------------------------
def test_virtual_turn_is_their_acosf():
    step = F(math.pi / 40)
    for h in (0.0, 1.0, 2.5, -3.0, 40.0):
        a, b = F(h), F(F(h) + step)
        # rad_2_vec: double cos of the float, rounded; angle: acos of the clamped float dot product
        v1 = (F(math.cos(float(a))), F(math.sin(float(a))))
        v2 = (F(math.cos(float(b))), F(math.sin(float(b))))
        la = F(np.sqrt(F(F(v1[0] * v1[0]) + F(v1[1] * v1[1]))))
        lb = F(np.sqrt(F(F(v2[0] * v2[0]) + F(v2[1] * v2[1]))))
        dot = F(F(F(v1[0] * v2[0]) + F(v1[1] * v2[1])) / F(np.sqrt(F(la * lb))))
        expected = np.arccos(np.clip(dot, F(-1), F(1)), dtype=np.float32)
        assert float(virtual_turn_f32(a, b)) == pytest.approx(float(expected), abs=1e-7)
        assert abs(float(virtual_turn_f32(a, b)) - float(step)) < 5e-6


def test_authors_arithmetic_keeps_headings_as_they_do(exp1_world):
    """The physical heading is the authors' float32, fmod(θ, 2π) after redirected turns (it can be
    negative), not wrapped into (−π, π]."""
    from walker.controllers import make_controller
    from walker.defaults import AUTHORS_SEED
    from walker.simulation.sim import BatchSimulation, SimOptions

    sim = BatchSimulation(exp1_world, make_controller("arc"), make_reset_policy("r2fd"),
                          seed=AUTHORS_SEED, n_slots=1,
                          options=SimOptions(rng="c_rand", arithmetic="authors", trace=True))
    [r] = sim.run([0])
    h = r.trace[:, 4]
    assert np.array_equal(h, h.astype(np.float32))  # float32 values
    assert h.max() > math.pi and h.min() > -2 * math.pi and h.max() < 2 * math.pi



def test_freeze_turn_under_the_authors_arithmetic(exp1_world):
    """The freeze-turn (not the authors' reset) keeps its short turn at the turn speed and its
    frozen virtual view when the frame loop runs in the authors' float32."""
    from walker.controllers import make_controller
    from walker.defaults import AUTHORS_SEED
    from walker.simulation.frame import TRACE_COLUMNS
    from walker.simulation.sim import BatchSimulation, SimOptions

    col = {c: i for i, c in enumerate(TRACE_COLUMNS)}
    starts, turns = {}, {}
    for arithmetic in ("float64", "authors"):
        sim = BatchSimulation(exp1_world, make_controller("none"), make_reset_policy("freeze"),
                              seed=AUTHORS_SEED, n_slots=1,
                              options=SimOptions(rng="c_rand", arithmetic=arithmetic, trace=True))
        [r] = sim.run([0])
        assert r.status == "ok" and r.resets > 0
        starts[arithmetic] = s = int(np.flatnonzero(r.trace[:, col["reset_started"]])[0])
        n = int(np.flatnonzero(r.trace[s:, col["mode"]] != 2)[0])
        turns[arithmetic] = np.diff(np.unwrap(r.trace[s - 1: s + n, col["phys_heading_rad"]])).sum()
    tr = r.trace  # the authors' arithmetic
    s = starts["authors"]
    rows = tr[s: s + 60]
    resetting = rows[:, col["mode"]] == 2
    n = int(np.flatnonzero(~resetting)[0])
    virt = rows[:n + 1, [col["virt_x"], col["virt_y"], col["virt_heading_rad"]]]
    assert np.ptp(virt, axis=0).max() == 0.0  # the virtual view holds still
    turn = np.diff(np.unwrap(rows[:n + 1, col["phys_heading_rad"]]))
    step = exp1_world.user.turn_step_rad
    assert np.abs(turn[1:n]).max() <= step + 1e-6 and abs(turn[1:n].sum()) <= math.pi + 1e-5
    assert starts["float64"] == s  # none redirects: the first reset starts on the same frame
    assert abs(turns["authors"]) > 10 * step  # it turns ...
    assert turns["authors"] == pytest.approx(turns["float64"], abs=1e-4)  # ... as float64 does
