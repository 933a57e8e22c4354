"""Invariants of whole simulated trials over hypothesis-generated worlds (walker.simulation.sim).

Rooms of random size with random rectangles and regular polygons (flush with walls, touching each
other, or free-standing), random user turn speeds and timesteps, every controller, random seeds.
Checked on every traced frame against shapely, which shares no code with the engine:

* with :attr:`~walker.simulation.sim.SimOptions.hull_check`, the physical body (a circle of the user's radius)
  never overlaps a wall or an obstacle;
* in the default (authors') mode the user's physical *centre* never leaves the free space nor
  crosses an edge between frames (docs/model.md#contact; the body may then overlap an obstacle it walks past
  without facing it, see ``SimOptions.hull_check``), and the virtual path never enters a virtual
  obstacle or leaves the virtual room;
* every reset lasts its fixed number of frames (docs/model.md#reset-execution: the start frame plus
  ``UserSpec.reset_frames``, 81 with the paper's speeds) and moving obstacles hold still for their
  pauses (docs/model.md#moving-pause);
* visibility polygons seen from the poses the simulation visits agree with dense ray casting.

test_visibility.py checks visibility on generated worlds from arbitrary observers (on vertices and
edges too); here the observers are the ones the controllers meet.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely
from conftest import env, make_world
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from walker.controllers import CONTROLLERS, make_controller
from walker.defaults import (
    MOVING_MAX_STILL_PAUSES,
    PHYSICAL_PAUSE_EXTRA_FRAMES,
    VIRTUAL_PAUSE_EXTRA_FRAMES,
)
from walker.geometry.visibility import visibility_polygon
from walker.resets import make_reset_policy
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.sim import BatchSimulation, SimOptions
from walker.types import MovingObstacleSpec, UserSpec, frozen_array

COL = {c: i for i, c in enumerate(TRACE_COLUMNS)}
RESET = 2  # trace code of a reset frame
BODY_TOL_M = 1e-6
FIT_M = 0.75  # the generated rooms leave room for the user's 0.70 m clearance and then some
PROPS = settings(max_examples=25, deadline=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


# --- generated worlds ------------------------------------------------------------------------------
def _rect(x0, y0, w, h) -> Polygon:
    return Polygon([(x0, y0), (x0 + w, y0), (x0 + w, y0 + h), (x0, y0 + h)])


@st.composite
def _obstacles(draw, half_w: float, half_h: float, most: int, biggest_m: float) -> list[Polygon]:
    """Non-overlapping obstacles inside the room (touching each other and the walls allowed)."""
    room = _rect(-half_w, -half_h, 2 * half_w, 2 * half_h)
    out: list[Polygon] = []
    for _ in range(2 * draw(st.integers(1, most))):  # about half the candidates fit
        kind = draw(st.sampled_from(["rect", "flush", "ngon"]))
        if kind == "ngon":
            cx = draw(st.floats(-half_w, half_w))
            cy = draw(st.floats(-half_h, half_h))
            r = draw(st.floats(0.2, biggest_m / 2))
            k = draw(st.integers(3, 9))
            a0 = draw(st.floats(0.0, 2 * math.pi))
            cand = Polygon([(round(cx + r * math.cos(a0 + 2 * math.pi * i / k), 6),
                             round(cy + r * math.sin(a0 + 2 * math.pi * i / k), 6))
                            for i in range(k)])
        else:  # half-metre grid: flush and touching cases are common
            w = draw(st.integers(1, int(2 * biggest_m))) / 2
            h = draw(st.integers(1, int(2 * biggest_m))) / 2
            x0 = draw(st.integers(int(-2 * half_w), int(2 * (half_w - w)))) / 2
            y0 = draw(st.integers(int(-2 * half_h), int(2 * (half_h - h)))) / 2
            if kind == "flush":  # against a wall
                x0 = draw(st.sampled_from([x0, -half_w, half_w - w]))
            cand = _rect(x0, y0, w, h)
        if room.covers(cand) and all(cand.intersection(o).area == 0.0 for o in out):
            out.append(cand)
    return out


def _free(half_w, half_h, obstacles):
    free = _rect(-half_w, -half_h, 2 * half_w, 2 * half_h)
    return free.difference(shapely.union_all(obstacles)) if obstacles else free


def _loop_track(free, radius_m: float) -> np.ndarray | None:
    """A looped 40-point circular walk of radius 0.5 m that keeps a circle of radius_m clear."""
    room = free.buffer(-(radius_m + 0.55))
    if room.is_empty:
        return None
    c = np.asarray(room.representative_point().coords[0])
    a = np.linspace(0, 2 * math.pi, 40, endpoint=False)
    return c + 0.5 * np.column_stack([np.cos(a), np.sin(a)])


@st.composite
def worlds(draw, moving: bool = False):
    """(world, controller name, seed): a physical room of 6-12 m, a virtual room of 12-20 m."""
    pw, ph = draw(st.integers(6, 12)) / 2, draw(st.integers(6, 12)) / 2
    vw, vh = draw(st.integers(12, 20)) / 2, draw(st.integers(12, 20)) / 2
    pobs = draw(_obstacles(pw, ph, 6, 3.0))
    vobs = draw(_obstacles(vw, vh, 5, 3.0))
    pfree, vfree = _free(pw, ph, pobs), _free(vw, vh, vobs)
    # room to start in, and a virtual room in which the waypoint sampler cannot get cornered
    fit_p, fit_v = pfree.buffer(-FIT_M), vfree.buffer(-FIT_M)
    assume(fit_p.area >= 1.0 and fit_v.area >= 0.4 * vfree.area)
    assume(fit_v.geom_type == "Polygon")  # one region: no pocket to start a path in
    pmov, vmov = (), ()
    if moving:
        for free, which in ((pfree, "p"), (vfree, "v")):
            if draw(st.booleans()):
                track = _loop_track(free, 0.3)
                if track is not None:
                    m = MovingObstacleSpec(radius_m=0.3, sides=8, motion="trajectory",
                                           trajectory=frozen_array(track), loop=True)
                    pmov, vmov = ((m,), vmov) if which == "p" else (pmov, (m,))
    turn_deg = draw(st.sampled_from([90.0, 180.0, 72.0, 70.0]))
    user = UserSpec(turn_speed_rad_per_s=math.radians(turn_deg),
                    timestep_s=draw(st.sampled_from([0.05, 0.1])))
    world = make_world(
        env(_rect(-pw, -ph, 2 * pw, 2 * ph).exterior.coords[:-1],
            [o.exterior.coords[:-1] for o in pobs], pmov),
        env(_rect(-vw, -vh, 2 * vw, 2 * vh).exterior.coords[:-1],
            [o.exterior.coords[:-1] for o in vobs], vmov),
        user=user, waypoints=draw(st.integers(2, 4)), min_distance_m=1.5, max_distance_m=3.0,
    )
    return world, draw(st.sampled_from(sorted(CONTROLLERS))), draw(st.integers(0, 2**31))


def _run(world, controller: str, seed: int, **options):
    ctrl = make_controller(controller)
    sim = BatchSimulation(world, ctrl, make_reset_policy(ctrl.default_reset), seed=seed,
                          n_slots=1, options=SimOptions(trace=True, **options))
    [result] = sim.run([0])
    event(f"controller {controller}")
    event("resets" if result.resets else "no resets")
    event(f"{len(world.physical.obstacles)} physical obstacles" if world.physical.obstacles
          else "no physical obstacle")
    if world.physical.moving_obstacles or world.virtual.moving_obstacles:
        event("moving obstacles")
    return result


def _xy(result, side: str) -> np.ndarray:
    return result.trace[:, [COL[f"{side}_x"], COL[f"{side}_y"]]]


def _geometry(environment):
    """(free space, walls and static obstacles as one closed geometry, obstacle union)."""
    room = Polygon(environment.boundary)
    obstacles = shapely.union_all([Polygon(o) for o in environment.obstacles])
    free = room.difference(obstacles) if environment.obstacles else room
    solid = shapely.union_all([room.exterior, obstacles]) if environment.obstacles else room.exterior
    for g in (free, solid, obstacles):
        shapely.prepare(g)
    return free, solid, obstacles


def _steps(xy: np.ndarray) -> np.ndarray:
    """Line strings between consecutive distinct positions."""
    moved = np.any(xy[1:] != xy[:-1], axis=1)
    return shapely.linestrings(np.stack([xy[:-1][moved], xy[1:][moved]], axis=1))


# --- the body, the centre and the virtual path ---------------------------------------------------------
@pytest.mark.parametrize("controller", sorted(CONTROLLERS))
@settings(PROPS, max_examples=6)
@given(worlds())
def test_physical_body_never_overlaps_an_obstacle(controller, case):
    world, _, seed = case
    r = _run(world, controller, seed, hull_check=True)
    free, solid, _ = _geometry(world.physical)
    xy = _xy(r, "phys")
    d = shapely.distance(solid, shapely.points(xy))
    worst = int(np.argmin(d))
    assert d[worst] >= world.user.radius_m - BODY_TOL_M, (
        f"{controller}: frame {worst} at {xy[worst].tolist()} the body overlaps by "
        f"{world.user.radius_m - d[worst]:.6f} m ({r.status})")
    assert shapely.contains_xy(free, xy[:, 0], xy[:, 1]).all()


@PROPS
@given(worlds())
def test_centre_stays_legal_and_the_virtual_path_clear(case):
    world, controller, seed = case
    r = _run(world, controller, seed)
    for side, environment in (("phys", world.physical), ("virt", world.virtual)):
        free, _, obstacles = _geometry(environment)
        xy = _xy(r, side)
        inside = shapely.contains_xy(Polygon(environment.boundary), xy[:, 0], xy[:, 1])
        assert inside.all(), f"{side}: frame {int(np.argmin(inside))} outside the boundary"
        if environment.obstacles:  # strictly inside an obstacle is illegal; on its edge is not
            within = shapely.contains_xy(obstacles, xy[:, 0], xy[:, 1])
            assert not within.any(), f"{side}: frame {int(np.argmax(within))} inside an obstacle"
        steps = _steps(xy)
        crossing = ~shapely.covers(free, steps)
        assert not crossing.any(), f"{side}: step {steps[np.argmax(crossing)]} crosses an edge"
    assert r.virtual_distance_m > 0.0


# --- resets and pauses -----------------------------------------------------------------------------------
@PROPS
@given(worlds(moving=True))
def test_every_reset_lasts_its_fixed_number_of_frames(case):
    world, controller, seed = case
    # the authors' pauses: every reset start (re)starts every moving obstacle's pause
    world = dataclasses.replace(world, rules=dataclasses.replace(world.rules,
                                                                 moving_pause="authors"))
    r = _run(world, controller, seed)
    n = world.user.reset_frames
    assert n == round(2 * math.pi / world.user.turn_step_rad)
    mode = r.trace[:, COL["mode"]]
    starts = np.flatnonzero(r.trace[:, COL["reset_started"]])
    assert len(starts) == r.resets
    if r.status != "ok":  # the watchdog ended the trial at a reset start
        assert r.status.startswith("stuck")
        starts = starts[:-1]
    for s in starts:
        assert (mode[s:s + n + 1] == RESET).all(), f"reset at frame {s} ends early"
        if s + n + 1 < len(mode):
            assert mode[s + n + 1] != RESET, f"reset at frame {s} lasts more than {n + 1} frames"
    if r.status == "ok":
        assert r.reset_frames == (n + 1) * r.resets
    for side, extra in (("physical", PHYSICAL_PAUSE_EXTRA_FRAMES),
                        ("virtual", VIRTUAL_PAUSE_EXTRA_FRAMES)):
        centres = (r.moving_trace or {}).get(side)
        if centres is None:
            continue
        pause = n + extra
        for s in starts:
            held = centres[s:s + pause + 1]
            assert np.all(held == held[0]), f"{side} obstacle moved during the pause from {s}"
            later = starts[(starts > s) & (starts <= s + pause)]
            if s + pause + 1 < len(centres) and not len(later):  # then it walks on (a loop)
                assert np.any(centres[s + pause + 1] != centres[s + pause]), (side, s)


@PROPS
@given(worlds(moving=True))
def test_a_physical_moving_obstacle_never_stands_still_for_ever(case):
    # the default (bounded) pauses: at most MOVING_MAX_STILL_PAUSES pauses in a row, then it walks
    world, controller, seed = case
    assume(any(m.loop for m in world.physical.moving_obstacles))
    r = _run(world, controller, seed)
    centres = r.moving_trace["physical"]
    longest = MOVING_MAX_STILL_PAUSES * (world.user.reset_frames + PHYSICAL_PAUSE_EXTRA_FRAMES)
    for k, m in enumerate(world.physical.moving_obstacles):
        if not m.loop:
            continue
        still = np.all(centres[1:, k] == centres[:-1, k], axis=1)
        run = best = 0
        for s in still:
            run = run + 1 if s else 0
            best = max(best, run)
        assert best <= longest, f"obstacle {k} stood still {best} frames (at most {longest})"


# --- visibility from the poses the simulation visits ----------------------------------------------------
def _ray_distances(p, edges, rays) -> np.ndarray:
    return shapely.distance(shapely.Point(p), shapely.intersection(rays, edges))


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.filter_too_much])
@given(worlds(), st.integers(0, 2**32 - 1))
def test_visibility_agrees_with_dense_ray_casting(case, seed):
    world, controller, trial_seed = case
    r = _run(world, controller, trial_seed)
    rng = np.random.default_rng(seed)
    for side, environment in (("phys", world.physical), ("virt", world.virtual)):
        _, solid, _ = _geometry(environment)
        edges = shapely.union_all([shapely.LinearRing(ring) for ring in
                                   (environment.boundary, *environment.obstacles)])
        shapely.prepare(edges)
        x0, y0, x1, y1 = Polygon(environment.boundary).bounds
        far = 3.0 * max(x1 - x0, y1 - y0)
        xy = _xy(r, side)
        for p in xy[rng.choice(len(xy), size=min(4, len(xy)), replace=False)]:
            if shapely.distance(solid, shapely.Point(p)) < 1e-6:
                continue  # on an edge: the ray oracle is ambiguous there (test_visibility.py)
            ring = visibility_polygon(environment, p)
            theta = rng.uniform(0, 2 * math.pi) + np.arange(720) * (2 * math.pi / 720)
            ends = p + far * np.column_stack([np.cos(theta), np.sin(theta)])
            rays = shapely.linestrings(np.stack([np.broadcast_to(p, ends.shape), ends], axis=1))
            want = _ray_distances(p, edges, rays)
            got = _ray_distances(p, Polygon(ring).exterior, rays)
            worst = int(np.argmax(np.abs(got - want)))
            assert abs(got[worst] - want[worst]) <= 1e-7 * far, (
                f"{side} observer {p.tolist()}: ray {theta[worst]:.6f} rad sees "
                f"{got[worst]:.9f} m in the polygon, {want[worst]:.9f} m in the world")

