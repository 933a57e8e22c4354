"""pymunk's contacts are the truth; the fused loop's pre-test never contradicts them
(docs/model.md#contact-truth, docs/model.md#fused-loop).

Three oracles: pymunk itself, asked in every frame of random scenes (moving polygons of radius
0.1-3 m at 0-20 m/s, thin walls, corners, other users, bodies inside moving obstacles) and at
adversarial points (on the lines of edges, at vertices, a hair inside and outside a circle's
reach); and shapely's distances. (tests/test_fused.py walks the fused and the frame-by-frame
loop on worlds where a body ends up inside something wider than itself, worlds/cart.yaml and
worlds/bus.yaml.)
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely
from conftest import box, env, make_world, moving
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import walker
from walker.defaults import CONTACT_MARGIN_M
from walker.errors import SamplingError
from walker.files.worldfile import loads_world
from walker.files.worldgen import random_world_text
from walker.geometry.visindex import engine_index
from walker.simulation import frame as K
from walker.simulation.physics import BatchSpace
from walker.simulation.sim import BatchSimulation, SimOptions
from walker.simulation.state import EnvArrays, EnvGeometry
from walker.types import MovingObstacleSpec, frozen_array
from walker.world import Environment, place_moving_obstacles

NO, YES, ASK = K.ANSWER_NO, K.ANSWER_YES, K.ANSWER_ASK


_PROBE = BatchSimulation(walker.load_world(walker.bundled_world("exp1")), walker.make_controller("none"),
                         walker.make_reset_policy("r2c"), seed=0, n_slots=1)
"""Whose state structs K.classify takes (walker's own types: numba's cache of a kernel keeps the
types it was compiled for, and a type of this test module would break every other process's
loading of that cache)."""


def _env_arrays(e: Environment, segs: np.ndarray, rings: np.ndarray, use) -> EnvArrays:
    """Environment ``e`` with the given per-slot edges and rings, as K.measure takes it."""
    ix = engine_index(e, use=use)
    k = len(e.moving_obstacles)
    i0 = np.zeros((0, k), dtype=np.int64)  # moving-obstacle state: K.measure reads none of it
    return EnvArrays(k=k, sync=np.zeros(k, dtype=np.int64), loop=np.zeros(k, dtype=np.bool_),
                     tracks=np.zeros((0, k, 1, 2)), track_len=i0, idx=i0, pause=i0, still=i0,
                     cool=i0, centres=np.zeros((0, k, 2)), old_centres=np.zeros((0, k, 2)),
                     released=np.zeros(0, dtype=np.int64),
                     radii=np.ascontiguousarray(e.moving_radii),
                     sides=np.ascontiguousarray(e.moving_sides), segs=segs, ring_xy=rings,
                     geo=EnvGeometry(ring_off=e.ring_off, seg_obj=e.seg_obj, obj_kind=e.obj_kind,
                                     n_segs=int(e.n_segs), n_rings=int(e.n_rings),
                                     n_static_segs=int(e.n_static_segs),
                                     n_static_rings=int(e.n_static_rings),
                                     ring_static=int(e.ring_off[e.n_static_rings])),
                     use_index=ix.use,
                     ix=ix.arrays, h=np.zeros(16))


def _classify(sel, dist, radius, buffer):
    code = np.zeros((len(sel), K.N_CONTACTS), dtype=np.int64)
    K.classify(sel, _PROBE.s._replace(dist=dist, code=code, need=np.zeros(2, dtype=np.bool_)),
               _PROBE.c._replace(radius_m=float(radius), trigger_m=float(buffer),
                                 margin_m=float(CONTACT_MARGIN_M)), False)
    return code


def _codes(sim: BatchSimulation, sel: np.ndarray) -> np.ndarray:
    """What the fused loop's pre-test answers at the simulation's current state."""
    w = sim.world
    dist = np.full((sim.n_slots, 4), np.nan)
    for xy, m, e, col in ((sim.phys, sim.pm, w.physical, K.D_STATIC),
                          (sim.virt, sim.vm, w.virtual, K.D_VIRTUAL_STATIC)):
        env_ = _env_arrays(e, m.segs, m.ring_xy, None)
        K.measure(sel, xy, env_, dist, col, env_.use_index)
    return _classify(sel, dist, w.user.radius_m, w.user.trigger_distance_m)


class _Audit:
    """Wraps a simulation's pymunk questions: after each, the pre-test at the same state must
    not contradict any of pymunk's answers."""

    def __init__(self, sim: BatchSimulation) -> None:
        self.sim = sim
        self.counts = np.zeros((K.N_CONTACTS, 3), dtype=np.int64)  # answer x (no, yes, ask)
        self.inside = 0  # frames with the physical or virtual centre inside a moving polygon
        ask = sim._ask_pymunk

        def checked(stepped, **kw):
            ask(stepped, **kw)
            self.check()

        sim._ask_pymunk = checked

    def check(self) -> None:
        sim = self.sim
        live = sim.live.copy()
        code = _codes(sim, live)
        for b in np.flatnonzero(live):
            for i, name in enumerate(K.CONTACT_NAMES):
                c, p = code[b, i], bool(sim.pymunk[b, i])
                self.counts[i, c] += 1
                assert c == ASK or p == (c == YES), (
                    f"slot {b} frame {sim.frames[b]}: the pre-test says {name} is "
                    f"{'yes' if c == YES else 'no'}, pymunk says {p} at physical "
                    f"{sim.phys[b, :2].tolist()}, virtual {sim.virt[b, :2].tolist()}")
        for m, xy in ((sim.pm, sim.phys), (sim.vm, sim.virt)):
            e = m.env
            for b in np.flatnonzero(live):
                if K.moving_clearance(xy[b, 0], xy[b, 1], m.segs[b], m.ring_xy[b], e.ring_off,
                                      e.n_static_segs, e.n_static_rings, e.n_rings,
                                      m.arrays.radii) < 0:
                    self.inside += 1


def _moving(rng: np.random.Generator, env_: Environment, n: int, dt: float) -> tuple:
    """``n`` regular polygons of radius 0.1-3 m walking straight back and forth across the room's
    bounding box at 0-20 m/s (through walls and obstacles: the contact test does not care)."""
    x0, y0, x1, y1 = env_.bounds
    out = []
    for _ in range(n):
        r = float(rng.uniform(0.1, 3.0))
        speed = float(rng.choice([0.0, rng.uniform(0.1, 2.0), rng.uniform(2.0, 20.0)]))
        a = rng.uniform([x0, y0], [x1, y1])
        b = rng.uniform([x0, y0], [x1, y1])
        steps = max(2, int(np.hypot(*(b - a)) / max(speed * dt, 1e-9)) + 1) if speed else 2
        steps = min(steps, 400)
        t = np.linspace(0.0, 1.0, steps)[:, None]
        track = a + t * (b - a) if speed else np.repeat(a[None], 2, axis=0)
        out.append(MovingObstacleSpec(radius_m=r, sides=int(rng.integers(3, 13)),
                                      motion="trajectory", trajectory=frozen_array(track),
                                      loop=True))
    return tuple(out)


def _scene(seed: int):
    rng = np.random.default_rng(seed)
    text = random_world_text(rng, waypoints=4, pedestrians=int(rng.integers(0, 3)))
    world = loads_world(text, source=f"scene-{seed}.yaml")
    dt = world.user.timestep_s
    phys = dataclasses.replace(world.physical.spec, moving_obstacles=(
        world.physical.moving_obstacles + _moving(rng, world.physical, int(rng.integers(0, 4)), dt)))
    virt = dataclasses.replace(world.virtual.spec, moving_obstacles=(
        world.virtual.moving_obstacles + _moving(rng, world.virtual, int(rng.integers(0, 4)), dt)))
    world = dataclasses.replace(world, physical=Environment(phys), virtual=Environment(virt))
    if rng.random() < 0.3:  # the authors' centre-only rules: the body overlaps walls too
        world = dataclasses.replace(world, rules=dataclasses.replace(
            world.rules, contact="centre", facing_normal="line", reset_escape=False))
    users = int(rng.integers(1, 4))
    controller = str(rng.choice(["none", "s2c", "apf", "vispoly"]))
    return world, users, controller


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1))
def test_the_pre_test_never_contradicts_pymunk_in_random_scenes(seed):
    world, users, name = _scene(seed)
    ctrl = walker.make_controller(name)
    policy = walker.make_reset_policy(ctrl.default_reset)
    sim = BatchSimulation(world, ctrl, policy, seed=seed, n_slots=2,
                          options=SimOptions(fused=False, users=users))
    audit = _Audit(sim)
    frames = 0
    try:
        for r in sim.run(range(2)):
            frames += r.frames
            assert r.status == "ok" or r.status.startswith("stuck"), r.status
    except SamplingError:  # no room for this many users' start poses
        assume(False)
    assert frames > 0 and audit.counts.sum() > 0


def test_the_pre_test_never_contradicts_pymunk_with_a_cart_and_buses():
    """Deterministic scenes with bodies inside moving obstacles wider than themselves: every
    answer is exercised, yes and no, and the centre is inside a moving polygon for a while."""
    total = np.zeros((K.N_CONTACTS, 3), dtype=np.int64)
    inside = 0
    for name, controller in (("cart", "arc"), ("bus", "vispoly")):
        world = walker.load_world(walker.bundled_world(name))
        ctrl = walker.make_controller(controller)
        sim = BatchSimulation(world, ctrl, walker.make_reset_policy(ctrl.default_reset), seed=0,
                              n_slots=2, options=SimOptions(fused=False))
        audit = _Audit(sim)
        assert all(r.status == "ok" for r in sim.run(range(2)))
        total += audit.counts
        inside += audit.inside
    for i, name in enumerate(K.CONTACT_NAMES):
        if name != "body_static":  # the whole-body rules keep the body off walls
            assert total[i, YES] > 0, name
        assert total[i, NO] > 0, name
    assert inside > 100


# --- adversarial points -----------------------------------------------------------------------
def _points_near(env_: Environment, centres: np.ndarray, radius: float,
                 rng: np.random.Generator) -> np.ndarray:
    """Points where a circle's contact is hardest to tell: on the lines of edges beyond their
    ends, at vertices, a hair inside and outside the radius, deep inside solids."""
    segs, rings = env_.slot_arrays(1)
    place_moving_obstacles(segs[0], rings[0], centres, env_.moving_radii, env_.moving_sides,
                           env_.n_static_segs, int(env_.ring_off[env_.n_static_rings]))
    out = []
    for ax, ay, bx, by in segs[0]:
        d = np.array([bx - ax, by - ay])
        u = d / np.linalg.norm(d)
        n = np.array([-u[1], u[0]])
        for gap in (0.0, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6, 2e-6, -2e-6, 1e-3, -1e-3, 0.3):
            for along in (radius + gap, 1.2 * radius, 0.5 * radius, 0.0):
                out.append(np.array([bx, by]) + along * u)  # on the edge's line, beyond b
                out.append(np.array([ax, ay]) - along * u)
            out.append(np.array([ax, ay]) + 0.5 * d + (radius + gap) * n)  # abeam, both sides
            out.append(np.array([ax, ay]) + 0.5 * d - (radius + gap) * n)
            w = rng.normal(size=2)
            out.append(np.array([ax, ay]) + (radius + gap) * w / np.linalg.norm(w))
    for ring_start, ring_stop in zip(env_.ring_off[:-1], env_.ring_off[1:], strict=True):
        ring = rings[0][ring_start:ring_stop]
        out.append(ring.mean(axis=0))  # deep inside an obstacle or moving polygon
    x0, y0, x1, y1 = env_.bounds
    out += list(rng.uniform([x0 - 3, y0 - 3], [x1 + 3, y1 + 3], size=(200, 2)))
    return np.array(out), segs[0], rings[0]


def _oracle(p: np.ndarray, env_: Environment, rings: np.ndarray) -> float:
    """shapely: the signed distance from p to the union of the solids (walls, obstacles, moving
    polygons), negative inside."""
    solid = shapely.box(*np.add(env_.bounds, (-1e4, -1e4, 1e4, 1e4))).difference(env_.free_space)
    for k in range(env_.n_static_rings, env_.n_rings):
        solid = solid.union(shapely.Polygon(rings[env_.ring_off[k]:env_.ring_off[k + 1]]))
    pt = shapely.Point(*p)
    return -solid.boundary.distance(pt) if solid.contains(pt) else solid.distance(pt)


@pytest.mark.parametrize("seed", range(4))
def test_pymunk_and_the_pre_test_at_adversarial_points(seed):
    """Thin walls, an L-shaped room with its corners, obstacles flush and free, moving polygons
    of 3 to 12 sides: at every point the pre-test's certain answers are pymunk's, and both agree
    with shapely's distances outside the 1 µm band."""
    rng = np.random.default_rng(seed)
    radius, buffer = 0.5, 0.7
    room = [[0, 0], [8, 0], [8, 3], [3, 3], [3, 7], [0, 7]]  # an L with a reflex corner
    obstacles = [box(5, 1, 5.05, 2.5),  # a thin wall
                 box(1, 1, 2, 2),
                 [[0.5, 4], [2, 4.5], [1, 6]]]
    movers = [moving([[0.0, 0.0]], radius=float(rng.uniform(0.1, 3.0)), sides=int(s))
              for s in rng.integers(3, 13, size=2)]
    e = Environment(env(room, obstacles, movers))
    centres = np.array([[6.5, 1.5], [1.5, 5.5]]) + rng.normal(scale=0.3, size=(2, 2))
    pts, segs, rings = _points_near(e, centres, radius, rng)
    n = len(pts)
    bs = BatchSpace(e, n, hull_radius_m=radius, buffer_radius_m=buffer)
    bs.place(pts, np.repeat(centres[None], n, axis=0), 0.05)
    c = bs.contacts()
    dist = np.zeros((n, 4))
    all_segs = np.repeat(segs[None], n, axis=0)
    all_rings = np.repeat(rings[None], n, axis=0)
    sel = np.ones(n, dtype=np.bool_)
    env_ = _env_arrays(e, all_segs, all_rings, False)
    K.measure(sel, pts, env_, dist, 0, env_.use_index)
    dist[:, 2:] = np.inf  # no virtual world here
    code = _classify(sel, dist, radius, buffer)
    asked = 0
    for b in range(n):
        s_all = min(dist[b, 0], dist[b, 1])
        truth = _oracle(pts[b], e, rings)
        if truth >= 0.0:  # outside every solid: the distance to their union
            assert abs(truth - s_all) < 1e-9, (pts[b], truth, s_all)
        else:  # inside one: walker's signed distance is negative too
            assert s_all < 1e-9, (pts[b], truth, s_all)
        for i, got, r in ((K.C_BODY_STATIC, c.body_static[b], radius),
                          (K.C_BODY_MOVING, c.body_moving[b], radius),
                          (K.C_BUFFER, c.buffer[b], buffer)):
            s = (dist[b, 0], dist[b, 1], s_all)[i]
            if code[b, i] != ASK:  # certain: pymunk must agree, and shapely
                assert abs(s - r) >= CONTACT_MARGIN_M * (1 - 1e-6)
                assert bool(got) == (code[b, i] == YES) == (s < r), (
                    f"{K.CONTACT_NAMES[i]} at {pts[b].tolist()}: pymunk {bool(got)}, the "
                    f"pre-test {code[b, i]}, distance {s!r} against radius {r}")
            else:
                assert abs(s - r) <= CONTACT_MARGIN_M * (1 + 1e-6)
                asked += 1
    assert asked > 0  # the band was probed


# --- a cart that runs over the user ------------------------------------------------------------
def _cart_world(track: np.ndarray):
    """A 9×8 m room with a 1.8 m square cart (a 4-gon of circumradius 0.9·√2, its edges 45° to
    the axes) on ``track``, an empty virtual room."""
    physical = env(box(-4.5, -4, 4.5, 4).tolist(),
                   moving=[moving(track, radius=0.9 * math.sqrt(2), sides=4, loop=True)])
    return make_world(physical, env(box(-10, -10, 10, 10).tolist()), name="cart-over")


def _standing(frames: int, heading: float = 1.0):
    from walker.paths import TrialPath
    from walker.types import Pose

    return TrialPath(path_index=0, physical_start=Pose(x_m=0.0, y_m=0.0, heading_rad=heading),
                     virtual_start=Pose(x_m=0.0, y_m=0.0, heading_rad=0.0),
                     entries=np.zeros((frames, 3)))


def _walk(world, trial, *, fused: bool):
    sim = BatchSimulation(world, walker.make_controller("none"), walker.make_reset_policy("r2fd"),
                          seed=0, n_slots=1, options=SimOptions(trace=not fused, fused=fused))
    [r] = sim.run_trials([trial])
    return r


COL = {c: i for i, c in enumerate(K.TRACE_COLUMNS)}


def _same(a, b) -> None:
    """Two results agree in every trials.csv column but the wall time (NaN equal to NaN)."""
    ra, rb = a.row(), b.row()
    diff = {k: (ra[k], rb[k]) for k in ra if k != "wall_time_s" and ra[k] != rb[k]
            and not (ra[k] != ra[k] and rb[k] != rb[k])}
    assert not diff, diff


def test_a_user_inside_a_parked_cart_is_in_contact_and_resets_at_once():
    """The cart stands over the user: no edge is within the reset buffer (0.9·√2/√2 = 0.9 m >
    0.7 m), yet the body overlaps the cart in every frame and the trigger fires at once."""
    world = _cart_world(np.array([[0.0, 0.0]]))
    r = _walk(world, _standing(60), fused=False)
    assert r.trace[:, COL["contact_body_moving"]].all()
    assert r.collision_frames == r.frames and r.collisions == 1
    assert r.trace[1, COL["reset_started"]] == 1.0  # flagged in frame 0, started in frame 1
    assert r.resets == r.resets_moving >= 1
    _same(_walk(world, _standing(60), fused=True), r)


def test_a_body_run_over_by_a_cart_is_in_contact_in_every_frame_inside():
    r_cart = 0.9 * math.sqrt(2)
    world = _cart_world(np.column_stack([np.linspace(-3.2, 3.2, 107), np.zeros(107)]))
    r = _walk(world, _standing(400), fused=False)
    dx = np.abs(r.moving_trace["physical"][:, 0, 0] - r.trace[:, COL["phys_x"]])
    inside = dx < r_cart
    deep = (r_cart - dx) / math.sqrt(2) > world.user.trigger_distance_m  # no edge within 0.7 m
    assert deep.sum() > 5
    assert r.trace[inside, COL["contact_body_moving"]].all()
    assert r.trace[inside, COL["contact_buffer"]].all()
    far = (r_cart - dx) / math.sqrt(2) < -0.6  # every edge beyond the body's reach
    assert not r.trace[far, COL["contact_body_moving"]].any()
    assert r.collision_frames == int(r.trace[:, COL["contact_body_moving"]].sum())
    assert r.resets == r.resets_moving > 0
    _same(_walk(world, _standing(400), fused=True), r)
