"""glibc rand() emulation (walker.paths.crand) and the authors' path stream (walker.paths.authors)."""

from __future__ import annotations

import csv
import ctypes
import ctypes.util
import dataclasses
import gzip
import math
import platform
import threading
from pathlib import Path

import numpy as np
import pytest
from conftest import box, env, make_world, moving

from walker.files.worldfile import load_world
from walker.paths import expand_waypoints as expand_waypoints_f64
from walker.paths.authors import (
    AUTHORS_SEED,
    AuthorsPathStream,
    authors_stream,
    c_rand_paths,
    c_rand_trial,
    expand_waypoints,
)
from walker.paths.crand import RAND_MAX, GlibcRand, uniform_f32
from walker.types import MovingObstacleSpec, Pose

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"
SEEDS = [AUTHORS_SEED, 0, 1, 2, 12345, 2**31 - 1, 2**31, 2**32 - 1]


@pytest.fixture(scope="module")
def exp1_authors(exp1_world):
    """Exp 1 with ``simulation.arithmetic: authors``: c_rand_trial expands in float32."""
    return dataclasses.replace(exp1_world, rules=dataclasses.replace(exp1_world.rules,
                                                                     arithmetic="authors"))


# --- glibc rand() ----------------------------------------------------------------------------------
def _libc():
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        pytest.skip("needs glibc's rand()")
    libc = ctypes.CDLL(ctypes.util.find_library("c") or None)
    libc.srand.argtypes = [ctypes.c_uint]
    libc.srand.restype = None
    libc.rand.argtypes = []
    libc.rand.restype = ctypes.c_int
    return libc


@pytest.mark.parametrize("seed", SEEDS)
def test_first_10000_values_equal_glibc(seed):
    libc = _libc()
    libc.srand(seed)
    expected = [libc.rand() for _ in range(10_000)]
    g = GlibcRand(seed)
    got = [g.rand() for _ in range(5_000)] + g.take(5_000).tolist()
    assert got == expected


def test_seed_0_is_seed_1():
    assert GlibcRand(0).take(100).tolist() == GlibcRand(1).take(100).tolist()


def test_known_glibc_values():
    assert GlibcRand(1).take(3).tolist() == [1804289383, 846930886, 1681692777]


def test_state_copy_restore_and_skip():
    g = GlibcRand(AUTHORS_SEED)
    g.skip(777)
    s = g.state
    c = g.copy()
    a = g.take(1000)
    assert g.drawn == 1777
    g.state = s
    assert g.drawn == 777
    assert np.array_equal(g.take(1000), a)
    assert np.array_equal(c.take(1000), a)
    assert isinstance(hash(s), int)
    h = GlibcRand(AUTHORS_SEED)
    h.skip(777)
    assert h.state == s


@pytest.mark.parametrize("bad", [-1, 2**32, 1.0, True, "1"])
def test_bad_seed(bad):
    with pytest.raises(ValueError, match="seed"):
        GlibcRand(bad)


def test_uniform_is_float32_arithmetic():
    # RAND_MAX rounds up to 2**31 as a float: the top of [2, 6] is reachable, exactly.
    assert float(uniform_f32(RAND_MAX, 2.0, 6.0)) == 6.0
    assert float(uniform_f32(0, -math.pi, math.pi)) == float(-np.float32(math.pi))
    # rand() is rounded to float before dividing (spacing 128 below 2**31)
    assert float(uniform_f32(2**31 - 64, 0.0, 1.0)) == float(uniform_f32(2**31 - 1, 0.0, 1.0)) == 1.0
    assert float(uniform_f32(2**31 - 65, 0.0, 1.0)) == float(np.float32(1 - 2**-24))
    # ... and every step is float32: the float64 formula, rounded at the end, differs here
    r = 1_000_024
    assert float(uniform_f32(r, -math.pi, math.pi)) == float(np.float32(-3.138666868209839))
    assert float(np.float32(-math.pi + r / (RAND_MAX / (2 * math.pi)))) != float(
        uniform_f32(r, -math.pi, math.pi))
    g = GlibcRand(5)
    h = g.copy()
    assert g.uniform(-11.0, 6.0) == float(uniform_f32(h.rand(), -11.0, 6.0))


# --- the authors' path stream ----------------------------------------------------------------------
# Path 1 (index 0) of the Exp-1 pair, seed 3226288, glibc: the authors' simulator's start state.
PATH1_START = {"virtual": (4.500960, 0.050779), "physical": (5.122813, 3.384324),
               "theta_v": 4.820119, "theta_p": 1.249426}

# walker's own values for paths 0..9 (regression anchors, not independent checks): index, virtual
# start, physical start, θ_V, θ_P, virtual length (m), entries, rand() draws.
REGRESSION = [
    (0, (4.500960, 0.050779), (5.122813, 3.384324), 4.820119, 1.249426, 335.3143, 9250, 3504),
    (1, (-5.451315, 0.284306), (-0.846600, -5.175018), 1.656615, 0.137810, 348.1314, 9596, 3270),
    (2, (-5.542561, -5.186105), (0.352280, 5.204700), 0.188981, 1.707093, 361.4654, 9812, 2816),
    (3, (-3.438533, -5.019269), (-2.243142, -4.815019), 5.648982, 2.419121, 338.5047, 8941, 2926),
    (4, (-8.608944, -0.291085), (0.353141, 4.454863), 1.326084, 1.142710, 342.5609, 9476, 3682),
    (5, (-5.209320, 4.852064), (0.315382, -0.293650), 3.394538, 0.418341, 350.6264, 9558, 2952),
    (6, (0.230523, 4.271610), (4.809833, -0.074676), 3.176929, 6.072744, 351.4309, 9231, 3366),
    (7, (-4.985109, -0.402647), (1.504938, -4.876441), 2.065921, 1.636096, 355.4455, 9472, 3950),
    (8, (-6.228564, 5.056960), (0.195893, -3.716407), 0.383122, 2.045509, 338.6190, 9021, 3412),
    (9, (1.107598, -5.012419), (-4.803280, -2.494039), 0.008165, 1.377432, 341.8232, 9209, 3108),
]


def test_path1_start_state(exp1_world):
    t = c_rand_trial(exp1_world, AUTHORS_SEED, 0)
    v, p = t.virtual_start, t.physical_start
    assert (v.x_m, v.y_m) == pytest.approx(PATH1_START["virtual"], abs=1e-5)
    assert (p.x_m, p.y_m) == pytest.approx(PATH1_START["physical"], abs=1e-5)
    assert v.heading_rad == pytest.approx(PATH1_START["theta_v"], abs=1e-5)
    assert p.heading_rad == pytest.approx(PATH1_START["theta_p"], abs=1e-5)


def test_bundled_exp1_file_gives_the_same_stream(exp1_world):
    w = load_world(ROOT / "worlds" / "exp1.yaml")
    a, b = c_rand_trial(w, AUTHORS_SEED, 1), c_rand_trial(exp1_world, AUTHORS_SEED, 1)
    assert a.virtual_start == b.virtual_start and np.array_equal(a.entries, b.entries)


def test_path1_entries_equal_the_authors_trace(exp1_authors, exp1_world):
    """Every virtual entry of path 1, bit for bit, against the authors' simulator (tests/data)."""
    with gzip.open(DATA / "pasumi-exp1-path1-virtual.csv.gz", "rt") as f:
        rows = np.array([[float(r["virt_pos_x"]), float(r["virt_pos_y"]), float(r["virt_heading"])]
                         for r in csv.DictReader(f)])
    t = c_rand_trial(exp1_authors, AUTHORS_SEED, 0)
    s = t.virtual_start
    ours = np.vstack([[s.x_m, s.y_m, s.heading_rad], t.entries])
    # the authors log fmod(θ, 2π) in float; the file has 10 decimals (float32 values to ±5e-11)
    ours[:, 2] = np.fmod(ours[:, 2].astype(np.float32), np.float32(2 * math.pi))
    assert ours.shape == rows.shape == (9251, 3)
    assert np.abs(ours - rows).max() <= 5.1e-11
    # walker's own arithmetic expands the same draws in float64: the same entries to float32 noise
    t64 = c_rand_trial(exp1_world, AUTHORS_SEED, 0)
    assert t64.virtual_start == t.virtual_start and t64.entries.shape == t.entries.shape
    assert 0 < np.abs(t64.entries - t.entries).max() < 1e-3  # headings drift apart in float32


def test_paths_0_to_9_regression(exp1_world):
    s = authors_stream(exp1_world, AUTHORS_SEED)
    for k, vxy, pxy, tv, tp, length_m, n_entries, draws in REGRESSION:
        ap, t = s.path(k), s.trial(k)
        assert (ap.virtual_start.x_m, ap.virtual_start.y_m) == pytest.approx(vxy, abs=1e-6)
        assert (ap.physical_start.x_m, ap.physical_start.y_m) == pytest.approx(pxy, abs=1e-6)
        assert (ap.virtual_start.heading_rad, ap.physical_start.heading_rad) == pytest.approx(
            (tv, tp), abs=1e-6)
        assert t.virtual_length_m == pytest.approx(length_m, abs=1e-3)
        assert (len(t.entries), ap.draws) == (n_entries, draws)


def test_any_order_gives_the_serial_result(exp1_authors, exp1_world):
    serial = [c_rand_trial(exp1_authors, AUTHORS_SEED, k) for k in range(6)]
    # fresh streams (not the cached one): shuffled, and from several threads at once
    fresh = AuthorsPathStream(exp1_world, AUTHORS_SEED)
    for k in (5, 2, 0, 4, 1, 3):
        t = fresh.trial(k)
        assert t.virtual_start == serial[k].virtual_start
        assert np.array_equal(t.entries, serial[k].entries)
    shared = AuthorsPathStream(exp1_world, AUTHORS_SEED)
    got: dict[int, object] = {}
    threads = [threading.Thread(target=lambda k=k: got.__setitem__(k, shared.trial(k)))
               for k in (4, 0, 5, 2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for k, t in got.items():
        assert t.physical_start == serial[k].physical_start
        assert np.array_equal(t.entries, serial[k].entries)


def test_stream_state_at_path_starts(exp1_world):
    s = AuthorsPathStream(exp1_world, AUTHORS_SEED)
    g = GlibcRand(AUTHORS_SEED)
    g.rand()  # the authors' discarded value
    assert s.start_state(0) == g.state
    g.skip(s.path(0).draws + s.path(1).draws)
    assert s.start_state(2) == g.state
    assert s.start_state(2).drawn == 1 + 3504 + 3270


def test_c_rand_paths_and_seed_dependence(exp1_world):
    a = c_rand_paths(exp1_world, AUTHORS_SEED, 3)
    b = c_rand_paths(exp1_world, 1, 3)
    assert [p.path_index for p in a] == [0, 1, 2]
    assert a[0].waypoints.shape == (100, 2)
    assert a[0].virtual_start != b[0].virtual_start


def test_waypoints_obey_the_sampler_rules(exp1_world):
    from walker.geometry import clearance, is_legal

    venv = exp1_world.virtual
    ap = authors_stream(exp1_world, AUTHORS_SEED).path(3)
    q = np.vstack([[ap.virtual_start.x_m, ap.virtual_start.y_m], ap.waypoints])
    legs = np.hypot(*np.diff(q, axis=0).T)
    assert legs.min() >= 2.0 - 1e-5 and legs.max() <= 6.0 + 1e-5
    for x, y in q:
        assert is_legal(x, y, venv.ring_xy, venv.ring_off, venv.n_rings)
        assert clearance(x, y, venv.segs, venv.n_segs) > 0.7 - 1e-6


def test_unsupported_worlds(exp1_world):
    walkers = [MovingObstacleSpec(radius_m=0.5, sides=8, motion="orca")]
    orca = make_world(env(box(-5, -5, 5, 5).tolist()), env(box(-5, -5, 5, 5).tolist(), moving=walkers),
                      model="orca")
    with pytest.raises(ValueError, match="waypoints"):
        c_rand_trial(orca, AUTHORS_SEED, 0)
    ped = make_world(env(box(-5, -5, 5, 5).tolist(), moving=[moving([[0.0, 0.0], [1.0, 0.0]])]),
                     env(box(-5, -5, 5, 5).tolist()))
    with pytest.raises(ValueError, match="moving obstacles"):
        c_rand_trial(ped, AUTHORS_SEED, 0)
    with pytest.raises(ValueError, match="path index"):
        authors_stream(exp1_world, AUTHORS_SEED).path(-1)


# --- float32 expansion -----------------------------------------------------------------------------
KW = {"step_m": 0.05, "turn_step_rad": math.pi / 40}


def test_float32_expansion_drops_a_turn_that_rounds_to_zero():
    """A 1e-4 rad turn: float64 emits one remainder turn entry, the authors' float32 none
    (acosf of a dot product that rounds to 1.0f is exactly 0)."""
    start = Pose(x_m=1.0, y_m=2.0, heading_rad=0.5)
    a, length_m = 0.5 + 1e-4, 2.525
    wp = np.array([[1 + length_m * math.cos(a), 2 + length_m * math.sin(a)]], dtype=np.float32)
    e32 = expand_waypoints(start, wp, arithmetic="float32", **KW)
    e64 = expand_waypoints(start, wp, **KW)
    assert np.array_equal(e64, expand_waypoints_f64(start, wp, **KW))
    assert len(e64) == 52 and len(e32) == 51
    assert tuple(e64[0, :2]) == (1.0, 2.0) and e64[0, 2] == pytest.approx(a)  # the turn entry
    assert tuple(e32[0, :2]) != (1.0, 2.0) and np.all(e32[:, 2] == np.float32(0.5))  # walks at once
    assert tuple(e32[-1, :2]) == tuple(e64[-1, :2]) == tuple(wp[0].astype(np.float64))


def test_float32_expansion_matches_float64_up_to_rounding():
    start = Pose(x_m=0.0, y_m=0.0, heading_rad=0.0)
    wps = np.array([[0.0, 3.0], [-2.0, 3.5], [-2.0, -1.0], [1.3, -0.7]])
    e32 = expand_waypoints(start, wps, arithmetic="float32", **KW)
    e64 = expand_waypoints(start, wps, **KW)
    assert e32.shape == e64.shape
    assert np.abs(e32 - e64).max() < 1e-5
    assert e32.dtype == np.float64 and np.array_equal(e32, e32.astype(np.float32))
    with pytest.raises(ValueError, match="arithmetic"):
        expand_waypoints(start, wps, arithmetic="float16", **KW)


def test_float32_expansion_heading_accumulates_in_float32():
    # a 90° turn is 20 steps of float32(π/40): the heading is their float32 sum, not π/2
    start = Pose(x_m=0.0, y_m=0.0, heading_rad=0.0)
    e32 = expand_waypoints(start, np.array([[0.0, 3.0]]), arithmetic="float32", **KW)
    h = np.float32(0.0)
    for _ in range(20):
        h = np.float32(h + np.float32(math.pi / 40))
    turns = e32[(e32[:, 0] == 0) & (e32[:, 1] == 0)]
    assert len(turns) == 20 and turns[-1, 2] == float(h) != math.pi / 2
