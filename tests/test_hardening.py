"""Hostile input through the ``walker`` command: one error line, exit status 2, never a traceback.

Every class of defect a world file or a command line can have goes through ``walker validate`` and
``walker run`` (``walker.cli.main``). Each must print exactly one stderr line
``walker: error: FILE:LINE key.path: reason`` (file-level defects have no line or key), exit with
status 2 and finish quickly; nothing may hang, crash or be silently "fixed". The loader's exact
messages are tested rule by rule in test_worldfile.py; this file checks the whole command over
every class and the classes that file does not reach (limits, special files, long or multi-line
text, controller settings, sampling failures at run time, bad command lines).
"""

from __future__ import annotations

import math
import os
import signal
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import pytest

from walker.cli import main
from walker.files.worldfile import MAX_CSV_BYTES, MAX_DEPTH, MAX_FILE_BYTES, MAX_MOVING_FRAMES, MAX_NODES

ROOT = Path(__file__).resolve().parents[1]
GOOD = ROOT / "worlds" / "empty-square.yaml"

# A minimal valid world (lines 1-5); cases append lines from line 6 on.
OK = (
    "schema: 1\n"
    "physical:\n"
    "  boundary: [[0, 0], [10, 0], [10, 10], [0, 10]]\n"
    "virtual:\n"
    "  boundary: [[0, 0], [20, 0], [20, 20], [0, 20]]\n"
)
PHYS = "schema: 1\nphysical:\n  boundary: [[0, 0], [10, 0], [10, 10], [0, 10]]\n"  # lines 1-3
VIRT = "virtual:\n  boundary: [[0, 0], [20, 0], [20, 20], [0, 20]]\n"
MO = OK + "  moving_obstacles:\n    - "  # a virtual moving obstacle on line 7
TRAJ = MO + "{radius_m: 0.5, motion: trajectory, trajectory: t.csv}\n"


def ring(*xy: float) -> str:
    return "[" + ", ".join(f"[{x:g}, {y:g}]" for x, y in zip(xy[::2], xy[1::2], strict=True)) + "]"


def boundary(*xy: float) -> str:
    """A world whose physical boundary (line 3) is the given ring."""
    return f"schema: 1\nphysical:\n  boundary: {ring(*xy)}\n" + VIRT


def obstacles(*rings: str) -> str:
    """A world with physical obstacles, one per line from line 5 on."""
    return PHYS + "  obstacles:\n" + "".join(f"    - {r}\n" for r in rings) + VIRT


def bomb() -> str:
    """Billion laughs: ten levels of ten aliases each (10^10 strings if expanded)."""
    text = "schema: 1\na0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]\n"
    for i in range(1, 10):
        text += f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]\n"
    return text


def mkfifo(path: Path) -> None:
    os.mkfifo(path)


def sparse(size: int) -> Callable[[Path], None]:
    def make(path: Path) -> None:
        with open(path, "wb") as fh:
            fh.truncate(size)
    return make


class Case(NamedTuple):
    world: str | bytes | Callable[[], str | bytes] | Callable[[Path], None]
    """The world file's text or bytes, a function returning it, or a function making the file
    (``fifo``/``sparse``) at the path it is given."""
    where: str
    """What follows the file name: ``:LINE key.path`` (or ``:LINE``, or nothing)."""
    reason: str
    """A fragment of the reason (after ``where: ``), matched literally."""
    files: dict[str, str | bytes | Callable[[Path], None]] | None = None
    commands: tuple[str, ...] = ("validate", "run")


BAD = "bad.yaml"
T = "t.csv"

WORLD_CASES: dict[str, Case] = {
    # -- the file as a whole
    "empty": Case("", "", "the file is empty"),
    "blank-and-comments": Case("\n  \n# nothing\n", "", "the file is empty"),
    "not-yaml": Case("schema: 1\nphysical: {boundary: [[0, 0]\n", ":3", "not valid YAML"),
    "not-yaml-indent": Case("schema: 1\n  physical:\n boundary: x\n", ":2", "not valid YAML"),
    "top-list": Case("- schema\n- 1\n", ":1", "expected a mapping at the top level"),
    "top-scalar": Case("42\n", ":1", "expected a mapping at the top level (schema, physical, "
                       "virtual, ...), got a number: not a world file"),
    "binary-garbage": Case(bytes(range(256)) * 4, ":2", "not UTF-8 text: byte 0x80 at offset 128"),
    "control-characters": Case("schema: 1\n\x01\x02\n", ":2", "unacceptable character #x0001"),
    "lone-surrogate-escape": Case('schema: 1\nname: "\\ud800"\n', ":2", "not valid YAML"),
    "too-large": Case(sparse(MAX_FILE_BYTES + 1), "", f"the file is {MAX_FILE_BYTES + 1} bytes"),
    "too-many-values": Case(lambda: OK + "x: [" + "0," * MAX_NODES + "0]\n", ":6",
                            f"the document has more than {MAX_NODES} values"),
    "too-many-keys": Case(lambda: OK + "".join(f"k{i}: 0\n" for i in range(MAX_NODES // 2)), "",
                          f"the document has more than {MAX_NODES} values", commands=("validate",)),
    "deep-lists": Case(lambda: "schema: 1\nx: " + "[" * 100_000, ":2", "nest"),  # libyaml's own limit

    "deep-mappings": Case(lambda: "schema: 1\nx: " + "{a: " * 100_000, ":2",
                          f"nested more than {MAX_DEPTH} levels deep"),
    "deep-block": Case(lambda: "schema: 1\nx:\n" + "".join(" " * i + "- \n" for i in range(50)),
                       ":", f"nested more than {MAX_DEPTH} levels deep"),
    "alias-bomb": Case(bomb, ":2", "anchors and aliases are not supported (found anchor '&a0')"),
    "alias-undefined": Case("schema: 1\nx: *nothing\n", ":2", "anchors and aliases are not "
                            "supported"),
    "merge-key": Case(OK + "user:\n  <<: {radius_m: 0.3}\n", ":7 user.<<", "unknown key '<<'"),
    "two-documents": Case(OK + "---\n" + OK, ":6", "expected a single YAML document"),
    "python-tag": Case(OK + "name: !!python/object/apply:os.system [echo hi]\n", ":6",
                       "YAML tag '!!python/object/apply:os.system' is not supported"),
    # -- keys
    "duplicate-top-key": Case(OK + "schema: 1\n", ":6 schema", "duplicate key 'schema' (first at "
                              "line 1, again at line 6)"),
    "duplicate-nested-key": Case(OK + "user: {radius_m: 0.3, radius_m: 0.4}\n", ":6 "
                                 "user.radius_m", "duplicate key 'radius_m'"),
    "unknown-top-key": Case(OK + "phsyical: {}\n", ":6 phsyical", "unknown key 'phsyical' (did "
                            "you mean 'physical'?)"),
    "unknown-user-key": Case(OK + "user:\n  walk_speed: 1\n", ":7 user.walk_speed",
                             "(did you mean 'walk_speed_mps'?)"),
    "unknown-moving-key": Case(MO + "{radius_m: 0.5, motion: trajectory, trajectory: t.csv, "
                               "loops: true}\n", ":7 virtual.moving_obstacles[0].loops",
                               "(did you mean 'loop'?)", {T: "5,5\n"}),
    "unknown-key-no-match": Case(OK + "zzz: 1\n", ":6 zzz", "unknown key 'zzz' (expected one of: "
                                 "controllers, description"),
    "missing-key": Case("schema: 1\n" + VIRT, ":1", "missing required key 'physical'"),
    "missing-schema": Case(OK.replace("schema: 1\n", ""), ":1", "missing required key 'schema'"),
    "schema-version": Case(OK.replace("schema: 1", "schema: 3"), ":1 schema", "unsupported "
                           "schema version 3"),
    # -- wrong types
    "boundary-string": Case(PHYS.replace("[[0, 0], [10, 0], [10, 10], [0, 10]]", "square") + VIRT,
                            ":3 physical.boundary", "expected a list of [x, y] vertices, got "
                            "'square'"),
    "environment-list": Case("schema: 1\nphysical: [1, 2]\n" + VIRT, ":2 physical", "expected a "
                             "mapping, got a list of 2 items"),
    "obstacles-mapping": Case(PHYS + "  obstacles: {a: 1}\n" + VIRT, ":4 physical.obstacles",
                              "expected a list of obstacles"),
    "user-scalar": Case(OK + "user: fast\n", ":6 user", "expected a mapping, got 'fast'"),
    "radius-list": Case(OK + "user: {radius_m: [0.5]}\n", ":6 user.radius_m", "got a list of 1 "
                        "item"),
    "radius-quoted": Case(OK + "user: {radius_m: '0.5'}\n", ":6 user.radius_m", "radius_m is the "
                          "string '0.5' (quoted); write 0.5 without quotes"),
    "radius-null": Case(OK + "user: {radius_m: ~}\n", ":6 user.radius_m", "got null"),
    "sides-fraction": Case(MO + "{radius_m: 0.5, motion: trajectory, trajectory: t.csv, sides: "
                           "7.5}\n", ":7 virtual.moving_obstacles[0].sides", "expected an integer "
                           "in [3, 256], got 7.5", {T: "5,5\n"}),
    # -- booleans as numbers (and YAML 1.1 words)
    "bool-radius": Case(OK + "user: {radius_m: true}\n", ":6 user.radius_m", "got True"),
    "yes-speed": Case(OK + "user: {walk_speed_mps: yes}\n", ":6 user.walk_speed_mps", "got 'yes'"),
    "bool-count": Case(MO + "{radius_m: 0.5, motion: trajectory, trajectory: t.csv, count: "
                       "true}\n", ":7 virtual.moving_obstacles[0].count", "got True", {T: "5,5\n"}),
    "bool-vertex": Case(boundary(0, 0, 10, 0, 10, 10).replace("[10, 10]", "[true, 10]"),
                        ":3 physical.boundary[2][0]", "got True"),
    "off-for-bool": Case(MO + "{radius_m: 0.5, motion: trajectory, trajectory: t.csv, loop: "
                         "off}\n", ":7 virtual.moving_obstacles[0].loop", "expected true or false, "
                         "got 'off'", {T: "5,5\n"}),
    # -- NaN and infinity
    "nan-radius": Case(OK + "user: {radius_m: .nan}\n", ":6 user.radius_m", "expected a finite "
                       "number, got nan"),
    "inf-timestep": Case(OK + "user: {timestep_s: .inf}\n", ":6 user.timestep_s", "expected a "
                         "finite number, got inf"),
    "overflow-to-inf": Case(OK + "user: {walk_speed_mps: 1e400}\n", ":6 user.walk_speed_mps",
                            "expected a finite number, got inf"),
    "huge-integer": Case(OK + "path: {waypoints: " + "9" * 5000 + "}\n", ":6 path.waypoints",
                         "expected a finite number, got inf"),
    "nan-vertex": Case(boundary(0, 0, 10, 0, 10, 10).replace("[10, 0]", "[nan, 0]"),
                       ":3 physical.boundary[1][0]", "expected a finite number, got nan"),
    "minus-inf-vertex": Case(boundary(0, 0, 10, 0, 10, 10).replace("[10, 0]", "[-.inf, 0]"),
                             ":3 physical.boundary[1][0]", "expected a finite number, got -inf"),
    "far-vertex": Case(boundary(0, 0, 1e7, 0, 10, 10), ":3 physical.boundary[1][0]",
                       "expected a number in [-1e+06, 1e+06], got 10000000.0"),
    "nan-controller-param": Case(OK + "controllers:\n  arc: {threshold_m: .nan}\n",
                                 ":7 controllers.arc.threshold_m", "expected a finite number"),
    # -- rings
    "no-vertices": Case(boundary(), ":3 physical.boundary", "expected a ring of at least 3 "
                        "vertices, got 0"),
    "two-vertices": Case(boundary(0, 0, 10, 0), ":3 physical.boundary", "expected a ring of at "
                         "least 3 vertices, got 2"),
    "vertex-three-numbers": Case(boundary(0, 0, 10, 0, 10, 10).replace("[10, 0]", "[10, 0, 0]"),
                                 ":3 physical.boundary[1]", "expected a vertex [x, y] of two "
                                 "numbers, got a list of 3 items"),
    "repeated-vertex": Case(boundary(0, 0, 10, 0, 10, 0, 10, 10), ":3 physical.boundary[2]",
                            "vertex 2 (10, 0) repeats vertex 1"),
    "closed-ring": Case(boundary(0, 0, 10, 0, 10, 10, 0, 0), ":3 physical.boundary[3]",
                        "rings close by themselves"),
    "all-the-same-vertex": Case(boundary(1, 1, 1, 1, 1, 1), ":3 physical.boundary[1]",
                                "vertex 1 (1, 1) repeats vertex 0"),
    "collinear": Case(boundary(0, 0, 5, 5, 10, 10, 2, 2), ":3 physical.boundary", "ring encloses "
                      "no area (its 4 vertices are collinear)"),
    "bow-tie": Case(boundary(0, 0, 10, 10, 10, 0, 0, 10), ":3 physical.boundary", "polygon is "
                    "invalid (self-intersection at (5, 5))"),
    "spike": Case(boundary(0, 0, 10, 0, 5, 0, 5, 5), ":3 physical.boundary", "polygon is invalid "
                  "(self-intersection"),
    "figure-eight-obstacle": Case(obstacles(ring(1, 1, 3, 1, 2, 2, 3, 3, 1, 3, 2, 2)),
                                  ":5 physical.obstacles[0]", "polygon is invalid (ring "
                                  "self-intersection at (2, 2))"),
    # -- obstacles against the boundary and each other (overlaps are refused, not merged)
    "obstacle-outside": Case(obstacles(ring(11, 1, 12, 1, 12, 2, 11, 2)),
                             ":5 physical.obstacles[0]", "obstacle lies outside physical.boundary"),
    "obstacle-crossing": Case(obstacles(ring(9, 4, 11, 4, 11, 6, 9, 6)),
                              ":5 physical.obstacles[0]", "obstacle crosses physical.boundary (2 "
                              "m² of it lies outside"),
    "obstacle-around-room": Case(obstacles(ring(-1, -1, 11, -1, 11, 11, -1, 11)),
                                 ":5 physical.obstacles[0]", "obstacle crosses physical.boundary"),
    "obstacles-overlap": Case(obstacles(ring(1, 1, 3, 1, 3, 3, 1, 3), ring(2, 2, 4, 2, 4, 4, 2, 4)),
                              ":6 physical.obstacles[1]", "obstacle overlaps "
                              "physical.obstacles[0] ('obstacle 1') by 1 m² around (2.5, 2.5); "
                              "merge overlapping obstacles into one polygon"),
    "obstacle-twice": Case(obstacles(ring(1, 1, 3, 1, 3, 3), ring(1, 1, 3, 1, 3, 3)),
                           ":6 physical.obstacles[1]", "obstacle overlaps physical.obstacles[0]"),
    "obstacle-inside-obstacle": Case(obstacles(ring(1, 1, 5, 1, 5, 5, 1, 5),
                                               ring(2, 2, 3, 2, 3, 3, 2, 3)),
                                     ":6 physical.obstacles[1]", "merge overlapping obstacles"),
    "virtual-obstacles-overlap": Case(OK + "  obstacles:\n    - " + ring(1, 1, 3, 1, 3, 3, 1, 3)
                                      + "\n    - " + ring(2, 0.5, 4, 0.5, 4, 2, 2, 2) + "\n",
                                      ":8 virtual.obstacles[1]", "obstacle overlaps "
                                      "virtual.obstacles[0]"),
    # -- the user must fit, and a path must fit
    "room-too-small": Case(boundary(0, 0, 1, 0, 1, 1, 0, 1), ":2 physical", "no position is at "
                           "least 0.70 m from every wall and obstacle"),
    "room-too-narrow": Case(boundary(0, 0, 100, 0, 100, 1.3, 0, 1.3), ":2 physical",
                            "the user (radius 0.5 m + reset buffer 0.2 m) does not fit"),
    "user-too-big": Case(OK + "user: {radius_m: 8}\n", ":2 physical", "no position is at least "
                         "8.20 m from every wall"),
    "room-filled-by-obstacles": Case(obstacles(ring(0, 0, 10, 0, 10, 5, 0, 5),
                                               ring(0, 5, 10, 5, 10, 10, 0, 10)),
                                     ":2 physical", "does not fit"),
    "fits-almost-nowhere": Case(boundary(0, 0, 100, 0, 100, 100, 0, 100).replace(
        VIRT, "  obstacles:\n    - " + ring(1.5, 0, 100, 0, 100, 100, 0, 100, 0, 1.5, 1.5, 1.5)
        + "\n" + VIRT), ":2 physical", "the user fits in only 0.01 m²"),
    "no-room-for-a-waypoint": Case(PHYS + "virtual:\n  boundary: " + ring(0, 0, 2.5, 0, 2.5, 2.5,
                                                                           0, 2.5) + "\n",
                                   ":4 virtual", "no two waypoints can be min_distance_m = 2 m "
                                   "apart"),
    "no-room-for-long-legs": Case(OK + "path: {min_distance_m: 27, max_distance_m: 30}\n",
                                  ":6 path.min_distance_m", "no two waypoints can be "
                                  "min_distance_m = 27 m apart"),
    # -- ranges: radii, speeds, timestep, bounds
    "user-radius-zero": Case(OK + "user: {radius_m: 0}\n", ":6 user.radius_m", "expected a number "
                             "in (0, inf), got 0"),
    "user-radius-negative": Case(OK + "user: {radius_m: -0.5}\n", ":6 user.radius_m", "got -0.5"),
    "reset-buffer-negative": Case(OK + "user: {reset_buffer_m: -0.1}\n", ":6 user.reset_buffer_m",
                                  "expected a number in [0, inf), got -0.1"),
    "walk-speed-zero": Case(OK + "user: {walk_speed_mps: 0}\n", ":6 user.walk_speed_mps", "got 0"),
    "turn-speed-negative": Case(OK + "user: {turn_speed_deg_per_s: -90}\n",
                                ":6 user.turn_speed_deg_per_s", "got -90"),
    "timestep-zero": Case(OK + "user: {timestep_s: 0}\n", ":6 user.timestep_s", "expected a number "
                          "in (0, 1], got 0"),
    "timestep-negative": Case(OK + "user: {timestep_s: -0.05}\n", ":6 user.timestep_s", "got "
                              "-0.05"),
    "turn-per-frame": Case(OK + "user: {turn_speed_deg_per_s: 3600, timestep_s: 0.5}\n",
                           ":6 user.turn_speed_deg_per_s", "expected at most 360° per frame"),
    "path-min-gt-max": Case(OK + "path: {min_distance_m: 6, max_distance_m: 2}\n",
                            ":6 path.min_distance_m", "expected min_distance_m <= max_distance_m"),
    "path-waypoints-zero": Case(OK + "path: {waypoints: 0}\n", ":6 path.waypoints",
                                "expected an integer in [1, 100000], got 0"),
    "moving-radius-zero": Case(MO + "{radius_m: 0, motion: trajectory, trajectory: t.csv}\n",
                               ":7 virtual.moving_obstacles[0].radius_m", "got 0", {T: "5,5\n"}),
    "moving-radius-negative": Case(MO + "{radius_m: -1, motion: trajectory, trajectory: t.csv}\n",
                                   ":7 virtual.moving_obstacles[0].radius_m", "got -1", {T: "5,5\n"}),
    "moving-speed-zero": Case(MO + "{radius_m: 0.5, motion: waypoints, speed_mps: 0, waypoints: "
                              "[[2, 2], [5, 5]]}\n", ":7 virtual.moving_obstacles[0].speed_mps",
                              "expected a number in (0, 100], got 0"),
    "moving-speed-negative": Case(MO + "{radius_m: 0.5, motion: waypoints, speed_mps: -1, "
                                  "waypoints: [[2, 2], [5, 5]]}\n",
                                  ":7 virtual.moving_obstacles[0].speed_mps", "got -1"),
    "moving-count-zero": Case(MO + "{radius_m: 0.5, motion: trajectory, trajectory: t.csv, "
                              "count: 0}\n", ":7 virtual.moving_obstacles[0].count", "got 0",
                              {T: "5,5\n"}),
    # -- controller settings in the world file (checked by the command, not the loader)
    "unknown-controller": Case(OK + "controllers:\n  vispol: {}\n", ":7 controllers.vispol",
                               "unknown controller 'vispol' (did you mean 'vispoly'?)"),
    "unknown-controller-param": Case(OK + "controllers:\n  arc:\n    treshold_m: 0.2\n",
                                     ":8 controllers.arc.treshold_m", "unknown parameter "
                                     "'treshold_m' (did you mean 'threshold_m'?)"),
    "gain-min-gt-max": Case(OK + "controllers:\n  arc:\n    min_rotation_gain: 1.5\n",
                            ":8 controllers.arc.min_rotation_gain", "min_rotation_gain (1.5) must "
                            "not exceed max_rotation_gain (1.24)"),
    "gain-bounds-crossed": Case(OK + "controllers:\n  vispoly:\n    min_translation_gain: 1.1\n"
                                "    max_translation_gain: 0.9\n",
                                ":8 controllers.vispoly.min_translation_gain",
                                "min_translation_gain (1.1) must not exceed max_translation_gain "
                                "(0.9)"),
    "gain-negative": Case(OK + "controllers:\n  arc:\n    max_translation_gain: -1\n",
                          ":8 controllers.arc.max_translation_gain", "expected a number in (0, "
                          "inf), got -1"),
    "gain-bool": Case(OK + "controllers:\n  arc:\n    max_translation_gain: true\n",
                      ":8 controllers.arc.max_translation_gain", "got True"),
    "unknown-reset-policy": Case(OK + "controllers:\n  arc:\n    reset: r2df\n",
                                 ":8 controllers.arc.reset", "unknown reset policy 'r2df'"),
    "controller-param-list": Case(OK + "controllers:\n  arc:\n    threshold_m: [1]\n",
                                  ":8 controllers.arc.threshold_m", "expected a scalar"),
    # -- moving obstacles and their trajectory files
    "trajectory-missing": Case(TRAJ, ":7 virtual.moving_obstacles[0].trajectory",
                               "trajectory file 't.csv'"),
    "trajectory-directory": Case(TRAJ, ":7 virtual.moving_obstacles[0].trajectory",
                                 "is not a regular file", {T: lambda p: p.mkdir()}),
    "trajectory-fifo": Case(TRAJ, ":7 virtual.moving_obstacles[0].trajectory",
                            "is not a regular file", {T: mkfifo}),
    "trajectory-unreadable": pytest.param(
        Case(TRAJ, ":7 virtual.moving_obstacles[0].trajectory", "cannot be read: Permission "
             "denied", {T: lambda p: (p.write_text("5,5\n"), p.chmod(0))}),
        marks=pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file")),
    "trajectory-binary": Case(TRAJ, ":7 virtual.moving_obstacles[0].trajectory",
                              "row 1: not UTF-8 text", {T: b"\x89PNG\r\n\x1a\n\xff\x00"}),
    "trajectory-too-large": Case(TRAJ, ":7 virtual.moving_obstacles[0].trajectory",
                                 f"is {MAX_CSV_BYTES + 1} bytes; expected at most {MAX_CSV_BYTES}",
                                 {T: sparse(MAX_CSV_BYTES + 1)}),
    "trajectory-empty": Case(TRAJ, ":7 virtual.moving_obstacles[0].trajectory", "has no 'x,y' "
                             "rows", {T: "x,y\n\n# nothing\n"}),
    "trajectory-bad-row": Case(TRAJ, ":7 virtual.moving_obstacles[0].trajectory", "row 3: "
                               "expected 'x,y'", {T: "x,y\n5,5\n5;6\n"}),
    "trajectory-nan-row": Case(TRAJ, ":7 virtual.moving_obstacles[0].trajectory", "row 2: "
                               "expected 'x,y' (two finite numbers", {T: "5,5\ninf,5\n"}),
    "trajectory-in-wall": Case(TRAJ, ":7 virtual.moving_obstacles[0].trajectory", "row 2: point "
                               "(0.2, 5) is 0.2 m from the nearest wall", {T: "5,5\n0.2,5\n"}),
    "trajectory-name-newline": Case(MO + '{radius_m: 0.5, motion: trajectory, trajectory: '
                                    '"a\\nb.csv"}\n', ":7 virtual.moving_obstacles[0].trajectory",
                                    "trajectory file 'a\\nb.csv'"),
    "trajectory-count-too-many-frames": Case(
        MO + "{radius_m: 0.1, motion: trajectory, trajectory: t.csv, count: 1000}\n",
        ":7 virtual.moving_obstacles[0].count", f"1000 moving obstacles in virtual with "
        f"trajectories of up to {MAX_MOVING_FRAMES // 1000 + 1} frames make",
        {T: "".join(f"{5 + i % 7},5\n" for i in range(MAX_MOVING_FRAMES // 1000 + 1))}),
    "waypoints-through-obstacle": Case(
        OK + "  obstacles: [" + ring(8, 8, 12, 8, 12, 12, 8, 12) + "]\n  moving_obstacles:\n"
        "    - {radius_m: 0.5, motion: waypoints, speed_mps: 1, waypoints: [[2, 10], [18, 10]]}\n",
        ":8 virtual.moving_obstacles[0].waypoints[0]", "the leg from waypoint 0 (2, 10) to "
        "waypoint 1 (18, 10) comes 0 m from a wall or obstacle"),
    "orca-without-orca-path": Case(MO + "{radius_m: 0.5, motion: orca}\n",
                                   ":7 virtual.moving_obstacles[0].motion", "motion 'orca' needs "
                                   "path.model: orca"),
    # -- long or multi-line text stays one short line
    "long-value": Case(OK + "user: {radius_m: " + "a" * 100_000 + "}\n", ":6 user.radius_m",
                       "(100000 characters)"),
    "long-key": Case(OK + '? "' + "k" * 100_000 + '"\n: 1\n', ":6 kkkk", "(100000 characters)"),
    "newline-in-key": Case(OK + '"us\\ner": {}\n', ":6 us\\ner", "unknown key 'us\\ner'"),
    "newline-in-value": Case(OK + 'user: {radius_m: "0.5\\n"}\n', ":6 user.radius_m",
                             "got '0.5\\n'"),
    # -- worlds that load but cannot be sampled: the run gives up with the reason
    "sampling-gives-up": Case(PHYS + "virtual:\n  boundary: " + ring(0, 0, 3.2, 0, 3.2, 3.2, 0, 3.2)
                              + "\npath: {min_distance_m: 2.5, max_distance_m: 3}\n", "",
                              "virtual path: no waypoint 2.5–3 m from", commands=("run",)),
}


@pytest.fixture(autouse=True)
def _no_hang():
    """Fail (instead of hanging the suite) if one command takes more than 60 s."""
    def expire(signum, frame):
        raise TimeoutError("the command did not finish within 60 s")

    old = signal.signal(signal.SIGALRM, expire)
    signal.alarm(60)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def _make(path: Path, content) -> None:
    if callable(content):
        if content.__code__.co_argcount:  # it makes the file itself
            content(path)
            return
        content = content()
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")


def _one_error_line(capsys) -> str:
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err and "Traceback" not in cap.out
    lines = cap.err.splitlines()
    assert len(lines) == 1, cap.err[:2000]
    assert lines[0].startswith("walker: error: "), lines[0]
    assert not cap.out.startswith("OK"), cap.out
    return lines[0]


def _cases(table: dict) -> list:
    out = []
    for name, case in table.items():
        marks = ()
        if isinstance(case, type(pytest.param(None))):
            case, marks = case.values[0], case.marks
        for command in case.commands:
            out.append(pytest.param(case, command, id=f"{name}-{command}", marks=marks))
    return out


@pytest.mark.parametrize("case, command", _cases(WORLD_CASES))
def test_hostile_world_file(tmp_path, capsys, case: Case, command: str):
    world = tmp_path / BAD
    _make(world, case.world)
    for name, content in (case.files or {}).items():
        _make(tmp_path / name, content)
    argv = ["validate", str(world)]
    if command == "run":
        argv = ["run", str(world), "--controller", "none", "--paths", "1", "--workers", "1",
                "--out", str(tmp_path / "out")]
    assert main(argv) == 2
    line = _one_error_line(capsys)
    head = f"walker: error: {world}{case.where}"
    assert line.startswith(head), f"{line[:300]!r} does not start with {head!r}"
    assert case.reason in line[len(head):], line[:600]
    assert len(line) < 1500, f"{len(line)} characters"


def test_validate_reports_every_bad_file_and_passes_good_ones(tmp_path, capsys):
    bad1, bad2 = tmp_path / "a.yaml", tmp_path / "b.yaml"
    bad1.write_text("")
    bad2.write_text(OK + "user: {radius_m: 0}\n")
    assert main(["validate", str(bad1), str(GOOD), str(bad2)]) == 2
    cap = capsys.readouterr()
    assert cap.out.splitlines() == [f"OK {GOOD}"]
    err = cap.err.splitlines()
    assert len(err) == 2 and "Traceback" not in cap.err
    assert err[0].startswith(f"walker: error: {bad1}: the file is empty")
    assert err[1].startswith(f"walker: error: {bad2}:6 user.radius_m: expected a number")


# --- bad command lines ---------------------------------------------------------------------------
def _run(tmp_path: Path, *extra: str, world: Path = GOOD, out: Path | None = None) -> list[str]:
    out = out or tmp_path / "out"
    return ["run", str(world), "--paths", "1", "--workers", "1", "--out", str(out), *extra]


def _file(path: Path) -> Path:
    path.write_text("")
    return path


ARG_CASES = {
    # (argv maker, fragments the line must contain; "{tmp}" stands for the test's folder)
    "unknown-controller-suggests": (lambda t: _run(t, "--controller", "vispolly"),
                                    ["unknown controller 'vispolly' (did you mean 'vispoly'?)"]),
    "unknown-controller-lists": (lambda t: _run(t, "--controller", "zzz"),
                                 ["unknown controller 'zzz' (expected one of: ", "vispoly"]),
    "unknown-parameter-suggests": (lambda t: _run(t, "--controller", "arc", "--param",
                                                  "min_rotation_gian=1"),
                                   ["controller 'arc': unknown parameter 'min_rotation_gian' (did "
                                    "you mean 'min_rotation_gain'?)"]),
    "unknown-reset-suggests": (lambda t: _run(t, "--controller", "arc", "--reset", "r2fdd"),
                               ["unknown reset policy 'r2fdd' (did you mean 'r2fd'?)"]),
    "compare-unknown-controller": (lambda t: ["compare", str(GOOD), "--controllers",
                                              "arc,vispolly", "--out", str(t / "out")],
                                   ["unknown controller 'vispolly' (did you mean 'vispoly'?)"]),
    "param-min-gt-max": (lambda t: _run(t, "--controller", "arc", "--param",
                                        "min_translation_gain=1.3"),
                         ["min_translation_gain (1.3) must not exceed max_translation_gain"]),
    "param-crossed-bounds": (lambda t: _run(t, "--controller", "vispoly", "--param",
                                            "min_translation_gain=1.2", "--param",
                                            "max_translation_gain=0.9"),
                             ["min_translation_gain (1.2) must not exceed max_translation_gain "
                              "(0.9)"]),
    "param-zero-gain": (lambda t: _run(t, "--controller", "arc", "--param",
                                       "max_rotation_gain=0"),
                        ["parameter 'max_rotation_gain': expected a number in (0, inf), got 0"]),
    "param-nan": (lambda t: _run(t, "--controller", "arc", "--param", "threshold_m=nan"),
                  ["parameter 'threshold_m': expected a finite number, got nan"]),
    "param-bool-for-number": (lambda t: _run(t, "--controller", "arc", "--param",
                                             "threshold_m=true"),
                              ["parameter 'threshold_m'", "got True"]),
    "param-word-for-number": (lambda t: _run(t, "--controller", "arc", "--param",
                                             "threshold_m=big"),
                              ["parameter 'threshold_m'", "got 'big'"]),
    "param-bad-choice": (lambda t: _run(t, "--controller", "arc", "--param", "smoothing=autors"),
                         ["parameter 'smoothing'", "(did you mean 'authors'?)"]),
    "param-without-equals": (lambda t: _run(t, "--controller", "arc", "--param", "threshold_m"),
                             ["argument --param: expected NAME=VALUE, got 'threshold_m'"]),
    "param-without-name": (lambda t: _run(t, "--controller", "arc", "--param", "=1"),
                           ["argument --param: expected NAME=VALUE, got '=1'"]),
    "paths-negative": (lambda t: _run(t, "--controller", "none", "--paths", "-1"),
                       ["argument --paths: expected a positive integer, got '-1'"]),
    "paths-fraction": (lambda t: _run(t, "--controller", "none", "--paths", "2.5"),
                       ["argument --paths: expected a positive integer, got '2.5'"]),
    "seed-negative": (lambda t: _run(t, "--controller", "none", "--seed", "-1"),
                      ["argument --seed: expected a non-negative integer, got '-1'"]),
    "workers-zero": (lambda t: _run(t, "--controller", "none", "--workers", "0"),
                     ["argument --workers: expected a positive integer, got '0'"]),
    "slots-word": (lambda t: _run(t, "--controller", "none", "--slots", "many"),
                   ["argument --slots: expected a positive integer, got 'many'"]),
    "missing-controller": (lambda t: _run(t), ["the following arguments are required: "
                                               "--controller"]),
    "unknown-option": (lambda t: _run(t, "--controller", "none", "--colour", "red"),
                       ["unknown option '--colour'"]),
    "unknown-command": (lambda t: ["walk", str(GOOD)], ["unknown command 'walk'"]),
    "run-missing-world": (lambda t: _run(t, "--controller", "none", world=t / "nope.yaml"),
                          ["no such world file", "nope.yaml"]),
    "run-world-is-directory": (lambda t: _run(t, "--controller", "none", world=t),
                               ["no such world file: '{tmp}'"]),
    "validate-missing-world": (lambda t: ["validate", str(t / "nope.yaml")],
                               ["{tmp}/nope.yaml: cannot read the world file: No such file or "
                                "directory"]),
    "validate-empty-directory": (lambda t: ["validate", str(t)],
                                 ["{tmp}: a folder with no .yaml file in it"]),
    "validate-fifo": (lambda t: (mkfifo(t / "pipe.yaml"), ["validate", str(t / "pipe.yaml")])[1],
                      ["pipe.yaml: is not a regular file"]),
    "validate-dev-zero": (lambda t: ["validate", "/dev/zero"],
                          ["/dev/zero: is not a regular file"]),
    "validate-nul-in-name": (lambda t: ["validate", "a\0b.yaml"], ["cannot read the world file: "
                                                                   "embedded null byte"]),
    "out-is-a-file": (lambda t: _run(t, "--controller", "none", out=_file(t / "f")),
                      ["cannot write to output folder", "File exists"]),
    "out-under-a-file": (lambda t: _run(t, "--controller", "none", out=_file(t / "f") / "o"),
                         ["cannot write to output folder", "Not a directory"]),
}


@pytest.mark.parametrize("make, fragments", ARG_CASES.values(), ids=ARG_CASES.keys())
def test_bad_command_line(tmp_path, capsys, make, fragments):
    assert main(make(tmp_path)) == 2
    line = _one_error_line(capsys)
    for f in fragments:
        assert f.replace("{tmp}", str(tmp_path)) in line, line
    assert not (tmp_path / "out" / "trials.csv").exists()


def test_no_error_class_leaves_output_behind(tmp_path, capsys):
    """A world refused by ``walker run`` writes nothing into --out (no half-made study)."""
    world = tmp_path / BAD
    world.write_text(OK + "user: {radius_m: 0}\n")
    out = tmp_path / "out"
    assert main(["run", str(world), "--controller", "none", "--paths", "1", "--out", str(out)]) == 2
    _one_error_line(capsys)
    assert not out.exists() or not any(out.iterdir())



def test_copies_of_a_moving_obstacle_share_one_trajectory(tmp_path):
    """``count`` replicates an entry without copying its trajectory (1000 copies of a 1M-frame CSV
    would otherwise need 16 GB before the limit on moving-obstacle frames could even apply)."""
    from walker.files.worldfile import load_world

    (tmp_path / T).write_text("".join(f"{5 + i % 7},5\n" for i in range(1000)))
    world = tmp_path / BAD
    world.write_text(MO + "{radius_m: 0.1, motion: trajectory, trajectory: t.csv, count: 50}\n")
    moving = load_world(world).virtual.moving_obstacles
    assert len(moving) == 50 and len({id(m.trajectory) for m in moving}) == 1
    assert not moving[0].trajectory.flags.writeable


# --- long runs and big worlds --------------------------------------------------------------------
def _rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    pytest.skip("no /proc/self/status")


def test_memory_stays_flat_over_many_short_paths():
    """RSS after 60 short paths is within a few MB of RSS after 20 (scripts/memory_check.py runs
    1000 full paths); results are dropped as they come, as the experiment runner does."""
    import gc
    from dataclasses import replace
    from types import MappingProxyType

    from walker.controllers import make_controller
    from walker.files.worldfile import load_world
    from walker.resets import make_reset_policy
    from walker.simulation.sim import BatchSimulation

    world = load_world(ROOT / "worlds" / "exp1.yaml")
    params = MappingProxyType(dict(world.path.params, waypoints=3))
    world = replace(world, path=replace(world.path, params=params))
    sim = BatchSimulation(world, make_controller("arc"), make_reset_policy("r2fd"), seed=0,
                          n_slots=4)
    assert all(r.status == "ok" for r in sim.run(range(20)))  # warm: kernels, array sizes
    gc.collect()
    before = _rss_mb()
    assert all(r.status == "ok" for r in sim.run(range(20, 60)))
    gc.collect()
    assert _rss_mb() - before < 4.0


def _regular(cx: float, cy: float, r: float, sides: int) -> str:
    a = [2 * math.pi * i / sides for i in range(sides)]
    return "[" + ", ".join(f"[{cx + r * math.cos(t):.9f}, {cy + r * math.sin(t):.9f}]" for t in a) + "]"


def _dense(half: float) -> tuple[str, int]:
    """An environment of a square room, a 1000-gon pillar and a grid of small squares."""
    rings = [_regular(0.0, 0.0, 3.0, 1000)]
    grid = [-half + 2 + i * (2 * half - 4) / 16 for i in range(17)]
    for x in grid:
        for y in grid:
            if math.hypot(x, y) > 5:
                rings.append(ring(x - 0.15, y - 0.15, x + 0.15, y - 0.15, x + 0.15, y + 0.15,
                                  x - 0.15, y + 0.15))
    text = f"  boundary: {ring(-half, -half, half, -half, half, half, -half, half)}\n  obstacles:\n"
    return text + "".join(f"    - {r}\n" for r in rings), 4 + 1000 + 4 * (len(rings) - 1)


@pytest.mark.parametrize("controller", ["arc", "vispoly"])
def test_a_world_of_2000_edges_runs_correctly(tmp_path, controller):
    """2,000+ obstacle edges per room: loads, and short paths finish with the body clear of every
    obstacle (the default rules: the body, not just the centre, stays out)."""
    import shapely

    from walker.controllers import make_controller
    from walker.files.worldfile import load_world
    from walker.resets import make_reset_policy
    from walker.simulation.frame import TRACE_COLUMNS
    from walker.simulation.sim import BatchSimulation, SimOptions

    physical, n_phys = _dense(15.0)
    virtual, n_virt = _dense(25.0)
    world_file = tmp_path / "dense.yaml"
    world_file.write_text(f"schema: 1\nphysical:\n{physical}virtual:\n{virtual}"
                          "path: {waypoints: 5}\n")
    world = load_world(world_file)
    assert world.physical.n_segs == n_phys >= 2000 and world.virtual.n_segs == n_virt >= 2000
    sim = BatchSimulation(world, make_controller(controller), make_reset_policy("r2fd"), seed=1,
                          n_slots=2, options=SimOptions(trace=True))
    col = {c: i for i, c in enumerate(TRACE_COLUMNS)}
    room = shapely.Polygon(world.physical.boundary)
    solid = shapely.union_all([room.exterior, *map(shapely.Polygon, world.physical.obstacles)])
    shapely.prepare(solid)
    results = list(sim.run(range(2)))
    for r in results:
        assert r.status == "ok" and r.frames > 1000 and r.resets > 0
        xy = r.trace[:, [col["phys_x"], col["phys_y"]]]
        assert shapely.contains_xy(room, xy[:, 0], xy[:, 1]).all()
        d = shapely.distance(solid, shapely.points(xy))
        assert d.min() >= world.user.radius_m - 1e-6, f"path {r.path}: overlap {0.5 - d.min():.4f} m"
