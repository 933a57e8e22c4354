"""Conformance of every registered controller: gains within the perceptual bounds
on every frame of real walks, same seed → same run, observations and worlds never mutated,
batched decisions equal single-slot ones."""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest
from conftest import EXP1_PHYSICAL, EXP1_VIRTUAL, EXP2_PHYSICAL, EXP2_VIRTUAL, make_world, stack_observations

from walker.controllers import CONTROLLERS, make_controller
from walker.controllers.base import BaseController
from walker.observation import Gains, Observation
from walker.resets import make_reset_policy
from walker.simulation.sim import BatchSimulation

NAMES = sorted(CONTROLLERS)

# Perceptual envelope of the bundled defaults: Steinicke et al.'s rotation 0.67–1.24 and translation
# 0.86–1.26 (docs/model.md#thresholds), the authors' S2C rotation gains 1.35 / 0.81
# (docs/model.md#s2c), and curvature no stronger than the 7.5 m radius at 1 m/s
# (docs/model.md#thresholds, docs/model.md#s2c: 7.5 °/s).
ROTATION = (0.67, 1.35)
TRANSLATION = (0.86, 1.26)
CURVATURE_RAD_PER_S = 1.0 / 7.5 + 1e-12
# OpenRDW's Messinger APF steers up to 15 °/s near walls and turns by OpenRDW's injections
# (P/V 1/1.49 .. 1/0.8), by design (docs/model.md#messinger-apf)
# and RDWT/OpenRDW's steer-to rule (S2O) shares one smoothing memory between rotation and walking
# frames, so a rotation injection (at most 30 °/s) can bleed into the curvature (docs/model.md#s2c)
ENVELOPE = {"messinger_apf": ((1 / 1.49 - 1e-12, 1.25 + 1e-12), TRANSLATION,
                              math.radians(15.0) + 1e-12),
            "s2o": ((1 / 1.49 - 1e-12, 1.25 + 1e-12), TRANSLATION, math.radians(30.0) + 1e-12)}


class Recorder(BaseController):
    """Wraps a controller: checks the observation is untouched by it and records its gains."""

    name = "recorder"

    def __init__(self, inner: BaseController) -> None:
        super().__init__()
        self.inner = inner
        self.default_reset = inner.default_reset
        self.records: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def bind(self, world, n_slots):
        super().bind(world, n_slots)
        self.inner.bind(world, n_slots)

    def start_trial(self, slot):
        self.inner.start_trial(slot)

    def decide(self, obs: Observation) -> Gains:
        before = [np.array(getattr(obs, f.name), copy=True) for f in fields(obs)
                  if isinstance(getattr(obs, f.name), np.ndarray)]
        segs = [obs.physical.segs.copy(), obs.virtual.segs.copy()]
        g = self.inner.decide(obs)
        after = [getattr(obs, f.name) for f in fields(obs)
                 if isinstance(getattr(obs, f.name), np.ndarray)]
        for a, b in zip(before, after, strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(segs[0], obs.physical.segs)
        np.testing.assert_array_equal(segs[1], obs.virtual.segs)
        d = obs.decide.copy()
        self.records.append((d, g.rotation[d].copy(), g.translation[d].copy(),
                             g.curvature_rad_per_s[d].copy()))
        return g


@pytest.fixture(scope="module")
def worlds():
    return [make_world(EXP1_PHYSICAL, EXP1_VIRTUAL, name="exp1-short", waypoints=12),
            make_world(EXP2_PHYSICAL, EXP2_VIRTUAL, name="exp2-short", waypoints=12)]


def _run(world, name, *, n_slots=3, seed=5, recorder=False):
    ctrl = make_controller(name)
    if recorder:
        ctrl = Recorder(ctrl)
    sim = BatchSimulation(world, ctrl, make_reset_policy(ctrl.default_reset), seed=seed,
                          n_slots=n_slots)
    return list(sim.run(range(4))), ctrl


@pytest.mark.parametrize("name", NAMES)
def test_gains_within_perceptual_bounds_and_inputs_untouched(worlds, name):
    for world in worlds:
        world_segs = (world.physical.segs.copy(), world.virtual.segs.copy())
        results, rec = _run(world, name, recorder=True)
        assert all(r.status == "ok" for r in results)
        assert rec.records, "the controller was never asked"
        rot = np.concatenate([r[1] for r in rec.records])
        trans = np.concatenate([r[2] for r in rec.records])
        curv = np.concatenate([r[3] for r in rec.records])
        assert np.all(np.isfinite(rot)) and np.all(np.isfinite(trans)) and np.all(np.isfinite(curv))
        rotation, translation, curvature = ENVELOPE.get(
            name, (ROTATION, TRANSLATION, CURVATURE_RAD_PER_S))
        assert rot.min() >= rotation[0] and rot.max() <= rotation[1], (rot.min(), rot.max())
        assert trans.min() >= translation[0] and trans.max() <= translation[1]
        assert np.abs(curv).max() <= curvature
        np.testing.assert_array_equal(world.physical.segs, world_segs[0])
        np.testing.assert_array_equal(world.virtual.segs, world_segs[1])
        if name != "none":  # a redirection controller redirects
            assert (rot != 1.0).any() or (trans != 1.0).any() or (curv != 0.0).any()


@pytest.mark.parametrize("name", NAMES)
def test_same_seed_same_run_any_slot_count(worlds, name):
    world = worlds[0]
    a, _ = _run(world, name, n_slots=3)
    b, _ = _run(world, name, n_slots=3)
    c, _ = _run(world, name, n_slots=1)
    def key(results):
        return sorted((r.path, r.resets, r.frames, r.virtual_distance_m, r.physical_distance_m,
                       r.undone_frames) for r in results)

    assert key(a) == key(b) == key(c)
    d, _ = _run(world, name, n_slots=3, seed=6)
    assert [r.virtual_distance_m for r in d] != [r.virtual_distance_m for r in a]


@pytest.mark.parametrize("name", NAMES)
def test_batched_decision_equals_single_slot(exp1_world, name):
    rng = np.random.default_rng(11)
    poses = []
    for _ in range(6):
        p = (rng.uniform(-0.6, 0.6), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi))
        v = (rng.uniform(-10, 5), rng.uniform(-0.6, 0.6), rng.uniform(-math.pi, math.pi))
        turn = rng.random() < 0.5
        delta = (0.0, 0.0, math.pi / 40) if turn else (0.05 * math.cos(v[2]), 0.05 * math.sin(v[2]), 0.0)
        poses.append((p, v, delta))
    single = []
    for p, v, delta in poses:
        ctrl = make_controller(name)
        ctrl.bind(exp1_world, 1)
        g = ctrl.decide(Observation.single(exp1_world, p, v, delta))
        single.append((g.rotation[0], g.translation[0], g.curvature_rad_per_s[0]))
    # the same observations stacked as one 6-slot batch
    obs = [Observation.single(exp1_world, p, v, delta) for p, v, delta in poses]
    batch = stack_observations(obs)
    ctrl = make_controller(name)
    ctrl.bind(exp1_world, len(poses))
    g = ctrl.decide(batch)
    assert list(zip(g.rotation, g.translation, g.curvature_rad_per_s, strict=True)) == single
