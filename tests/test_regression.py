"""Pinned results: chosen paths of the committed paper runs must come out exactly the same.

``media/paper/trials.csv`` (``walker paper --paths 100 --seed 0``: the paper's worlds with the
authors' rules), ``media/paper-body/trials.csv`` (the same with ``--hull-check``) and
``media/paper-c_rand/trials.csv`` (``walker paper --rng c_rand --paths 100``: the authors' random
streams, seed 3226288) are the figures the README quotes. A change of engine, controller, reset
or path model that moves any of them fails here, so every change of results is a deliberate one:
rerun ``walker paper`` (with and without ``--hull-check``, and with ``--rng c_rand``), commit the
new media, and say why in the commit.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

import walker

REPO = Path(__file__).resolve().parents[1]
PATHS = (0, 57)  # two of the 100 paths, each with a few hundred resets to get right
COMPARED = ("resets", "frames", "reset_frames", "undone_frames", "virtual_contact_frames",
            "collisions", "collision_frames", "escaped_resets", "guarded_resets", "pause_releases",
            "status")
MEASURED = ("virtual_distance_m", "physical_distance_m", "max_distance_to_center_m")


def _pinned(folder: str) -> dict[tuple[str, str, int], dict[str, str]]:
    with open(REPO / "media" / folder / "trials.csv", newline="") as fh:
        return {(r["world"], r["controller"], int(r["path"])): r for r in csv.DictReader(fh)}


PAPER = _pinned("paper")
BODY = _pinned("paper-body")
C_RAND = _pinned("paper-c_rand")


def _check(pinned, world: str, controller: str, paths, hull_check: bool, **kw) -> None:
    results = walker.simulate(walker.bundled_world(world), controller, paths=paths,
                              seed=kw.pop("seed", 0), hull_check=hull_check, **kw)
    for r in results:
        row = pinned[(world, controller, r.path)]
        got = r.row()
        diff = {k: (got[k], row[k]) for k in COMPARED if str(got[k]) != row[k]}
        for k in MEASURED:
            if abs(got[k] - float(row[k])) > 1e-9:
                diff[k] = (got[k], row[k])
        assert not diff, f"{world} {controller} path {r.path}: (now, pinned) {diff}"


@pytest.mark.parametrize("world", ["exp1", "exp2", "exp3", "exp4"])
@pytest.mark.parametrize("controller", ["vispoly", "arc", "apf", "s2c"])
def test_the_paper_run_is_reproduced(world, controller):
    _check(PAPER, world, controller, PATHS, hull_check=False)


@pytest.mark.parametrize(("world", "controller", "path"),
                         [("exp1", "apf", 80), ("exp1", "s2c", 23), ("exp3", "s2c", 33)])
def test_the_stall_guard_is_pinned(world, controller, path):
    # MR2C's stall guard decides resets of the paper run (docs/model.md#rescues): the paths where
    # it decides the most, so that a change of the guard or of its count fails here
    assert int(PAPER[(world, controller, path)]["guarded_resets"]) > 30
    _check(PAPER, world, controller, (path,), hull_check=False)


@pytest.mark.parametrize("controller", ["vispoly", "arc", "apf", "s2c"])
def test_the_whole_body_run_is_reproduced(controller):
    _check(BODY, "exp1", controller, (3,), hull_check=True)
    _check(BODY, "exp4", controller, (3,), hull_check=True)


@pytest.mark.parametrize("world", ["exp1", "exp2", "exp3"])
@pytest.mark.parametrize("controller", ["vispoly", "arc", "apf", "s2c"])
def test_the_c_rand_run_is_reproduced(world, controller):
    _check(C_RAND, world, controller, (57,), hull_check=False, rng="c_rand", seed=3226288)
