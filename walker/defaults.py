"""Every engine default in one place, each with the public source it comes from.

Citations: "paper §Title" = a section of Williams, Bera & Manocha 2021 (IEEE TVCG,
doi:10.1109/TVCG.2021.3106432); "pasumi@COMMIT FILE" = a file of the authors' simulator
(github.com/pasumi/pasumi); "docs/model.md#<anchor>" = walker's model reference, whose sources section
(docs/model.md#sources) lists every short form. Controllers keep their own parameter tables (with
citations) at the top of their module, so that adding a controller touches one file.
"""

from __future__ import annotations

import math

from walker.params import Param

__all__ = [
    "LIVE_PARAMS",
    "USER_PARAMS",
    "MAX_USERS",
    "MAX_PATHS",
    "USER_BODY_SIDES",
    "WAYPOINT_PARAMS",
    "ORCA_PARAMS",
    "FILE_PATH_PARAMS",
    "OPENRDW_PATH_PARAMS",
    "REPLAY_PARAMS",
    "PATH_MODEL_PARAMS",
    "SIMULATION_PARAMS",
    "CONTACT_MODES",
    "FACING_NORMALS",
    "MOVING_PAUSE_MODES",
    "ARITHMETIC_MODES",
    "PATH_RNGS",
    "ESCAPE_LOOKAHEAD_STEPS",
    "ESCAPE_SEARCH_STEP_RAD",
    "ESCAPE_REPEAT_RAD",
    "ESCAPE_CHAIN_MAX",
    "ESCAPE_CLEARANCE_TOL_M",
    "CENTER_TOLERANCE_M",
    "MOVING_MAX_STILL_PAUSES",
    "MOVING_WALK_AFTER_PAUSES",
    "NO_HIT_DISTANCE_M",
    "R2FD_DIRECTIONS",
    "INDEX_MIN_STATIC_EDGES",
    "CONTACT_MARGIN_M",
    "R2FD_FACING_EPS",
    "VIRTUAL_PAUSE_EXTRA_FRAMES",
    "PHYSICAL_PAUSE_EXTRA_FRAMES",
    "POST_DYNAMIC_RESET_FRAMES",
    "MOVING_OBSTACLE_SIDES",
    "MAX_SAMPLING_TRIES",
    "MAX_PLACEMENT_TRIES",
    "MAX_RESETS_WITHOUT_PROGRESS",
    "DEFAULT_SEED",
    "AUTHORS_SEED",
    "MIN_ROTATION_GAIN",
    "MAX_ROTATION_GAIN",
    "MIN_TRANSLATION_GAIN",
    "MAX_TRANSLATION_GAIN",
    "CURVATURE_RADIUS_M",
]

# --- perceptual gain bounds shared by ARC, Vis-Poly and APF -------------------------------------
# Steinicke et al. 2010 detection thresholds, as the paper (§"GetRedirectionGains") and the
# authors' code use them (docs/model.md#thresholds); controllers cite these in their tables.
MIN_ROTATION_GAIN = 0.67
"""Physical/virtual rotation gain when redirecting against the target (docs/model.md#thresholds)."""
MAX_ROTATION_GAIN = 1.24
"""Physical/virtual rotation gain when redirecting toward the target (docs/model.md#thresholds)."""
MIN_TRANSLATION_GAIN = 0.86
"""Lower translation-gain bound (docs/model.md#thresholds)."""
MAX_TRANSLATION_GAIN = 1.26
"""Upper translation-gain bound (docs/model.md#thresholds)."""
CURVATURE_RADIUS_M = 7.5
"""Curvature radius at full strength: 1/7.5 rad/s = 7.6394 °/s at 1 m/s (docs/model.md#thresholds)."""

# --- the simulated user (paper §"Simulated Environment"; docs/model.md#user) --------------------
MAX_USERS = 64
"""Most users in one physical room (a trial of N users takes N slots of a batch)."""
MAX_PATHS = 1_000_000
"""Most paths per world of one run (walker; the paper walks 100): a run plans its trials before
the first one starts, so a mistyped count is refused at once instead of filling the memory."""
USER_BODY_SIDES = 16
"""Sides of the regular polygon that stands for another user's body in a user's physical world
(the body circle's edges are at 98 % of its radius; docs/model.md#users)."""

USER_PARAMS: dict[str, Param] = {
    p.name: p
    for p in (
        Param(name="radius_m", default=0.5, kind=float, low=0.0, low_open=True, unit="m",
              cite="paper §Simulated Environment; docs/model.md#user", doc="radius of the user's circle"),
        Param(name="reset_buffer_m", default=0.2, kind=float, low=0.0, unit="m",
              cite="paper §Simulated Environment ('within 0.2 m'); docs/model.md#user (0.70 m)",
              doc="a reset triggers when the body comes this close to a physical obstacle"),
        Param(name="walk_speed_mps", default=1.0, kind=float, low=0.0, low_open=True,
              unit="m/s", cite="paper §Simulated Environment; docs/model.md#user",
              doc="virtual walking speed"),
        Param(name="turn_speed_deg_per_s", default=90.0, kind=float, low=0.0, low_open=True,
              high=3600.0, unit="deg/s", cite="paper §Simulated Environment; docs/model.md#user",
              doc="virtual turning speed (also the speed of the virtual 360° reset turn)"),
        Param(name="timestep_s", default=0.05, kind=float, low=0.0, low_open=True, high=1.0,
              unit="s", cite="paper §Simulated Environment; docs/model.md#user",
              doc="fixed simulation step"),
        Param(name="count", default=1, kind=int, low=1, high=MAX_USERS,
              cite="docs/model.md#users (the paper's conclusion names several users in one room "
                   "as the next step)",
              doc="users walking at once in the same physical room, each on their own virtual "
                  "path in their own copy of the virtual world"),
    )
}

# --- live sessions (docs/live.md) ---------------------------------------------------------------
LIVE_PARAMS: dict[str, Param] = {
    p.name: p
    for p in (
        Param(name="rate_hz", default=90.0, kind=float, low=1.0, high=1000.0, unit="Hz",
              cite="docs/live.md#frames (the refresh rate of common headsets)",
              doc="frames per second of a live room: its timestep is 1/rate"),
        Param(name="max_jump_m", default=0.5, kind=float, low=0.0, low_open=True, unit="m",
              cite="docs/live.md#safety (10x a 1.4 m/s walk's step at 10 Hz)",
              doc="a tracked position that moves farther than this in one pose is lost tracking"),
        Param(name="max_turn_deg", default=90.0, kind=float, low=0.0, low_open=True,
              high=180.0, unit="deg", cite="docs/live.md#safety",
              doc="a tracked heading that turns more than this in one pose is lost tracking"),
        Param(name="late_s", default=0.1, kind=float, low=0.0, low_open=True, unit="s",
              cite="docs/live.md#safety",
              doc="a pose that arrives later than this after it was taken is late (warned)"),
        Param(name="stale_s", default=0.5, kind=float, low=0.0, low_open=True, unit="s",
              cite="docs/live.md#safety",
              doc="a pose older than this is stale: not applied, the client is told to stop"),
        Param(name="linger_s", default=5.0, kind=float, low=0.0, unit="s",
              cite="docs/live.md#safety",
              doc="a disconnected user's body stays in the room this long, then leaves"),
        Param(name="behind_frames", default=3, kind=int, low=1, high=1000,
              cite="docs/live.md#safety",
              doc="the server is behind when a pose waited this many frame periods"),
        Param(name="warn_clearance_m", default=0.3, kind=float, low=0.0, unit="m",
              cite="docs/live.md#answers",
              doc="a contact warning when the body comes this close to a physical obstacle"),
        Param(name="max_message_bytes", default=16384, kind=int, low=256, high=1_000_000,
              cite="docs/live.md#protocol",
              doc="a longer message is refused with an error (the room goes on)"),
    )
}
"""The safety rules and limits of ``walker serve`` (docs/live.md#safety)."""

# --- path models (docs/model.md#paths) -----------------------------------------------------------
PATH_RNGS = ("numpy", "c_rand")
"""Choices of the ``waypoints`` model's ``rng`` (docs/model.md#c-rand)."""

WAYPOINT_PARAMS: dict[str, Param] = {
    p.name: p
    for p in (
        Param(name="waypoints", default=100, kind=int, low=1, high=100_000,
              cite="docs/model.md#waypoints; pasumi@c942b8e src/motion_model.cpp", doc="waypoints per path"),
        Param(name="min_distance_m", default=2.0, kind=float, low=0.0, low_open=True, unit="m",
              cite="docs/model.md#waypoints", doc="shortest leg between waypoints"),
        Param(name="max_distance_m", default=6.0, kind=float, low=0.0, low_open=True, unit="m",
              cite="docs/model.md#waypoints", doc="longest leg between waypoints"),
        Param(name="rng", default="numpy", kind=str, choices=PATH_RNGS,
              cite="docs/model.md#c-rand (c_rand: the C rand() stream of github.com/pasumi/"
                   "pasumi, src/config.cpp at 1978288)",
              doc="random stream of start poses and waypoints: numpy (independent numpy "
                  "Generators per path) or c_rand (glibc's rand() seeded with the run seed, drawn "
                  "in the authors' order, one stream across the paths of a run)"),
    )
}

ORCA_PARAMS: dict[str, Param] = {
    p.name: p
    for p in (
        Param(name="rounds", default=43, kind=int, low=1, high=10_000, cite="docs/model.md#orca",
              doc="goal rounds per path (43 gives the paper's ~136 m)"),
        Param(name="min_distance_m", default=2.0, kind=float, low=0.0, low_open=True, unit="m",
              cite="docs/model.md#orca (the waypoint sampler)", doc="goal ring inner radius"),
        Param(name="max_distance_m", default=6.0, kind=float, low=0.0, low_open=True, unit="m",
              cite="docs/model.md#orca", doc="goal ring outer radius"),
        Param(name="goal_separation_m", default=1.5, kind=float, low=0.0, unit="m",
              cite="docs/model.md#orca", doc="goals of one round are at least this far apart"),
        Param(name="arrival_radius_m", default=0.5, kind=float, low=0.0, low_open=True, unit="m",
              cite="docs/model.md#orca", doc="a round ends when the user is this close to its goal"),
        Param(name="neighbor_dist_m", default=15.0, kind=float, low=0.0, low_open=True, unit="m",
              cite="docs/model.md#orca (the authors' settings)", doc="ORCA neighbourDist"),
        Param(name="max_neighbors", default=10, kind=int, low=1, high=1000,
              cite="docs/model.md#orca (the authors' settings)", doc="ORCA maxNeighbors"),
        Param(name="time_horizon_s", default=2.0, kind=float, low=0.0, low_open=True, unit="s",
              cite="docs/model.md#orca (the authors' settings)", doc="ORCA timeHorizon"),
        Param(name="time_horizon_obst_s", default=2.0, kind=float, low=0.0, low_open=True,
              unit="s", cite="docs/model.md#orca (the authors' settings)", doc="ORCA timeHorizonObst"),
        Param(name="wall_thickness_m", default=1.0, kind=float, low=0.0, low_open=True, unit="m",
              cite="docs/model.md#orca", doc="thickness of the wall slabs given to ORCA"),
        Param(name="max_steps_per_round", default=20_000, kind=int, low=1,
              cite="walker (the authors' loop can hang, docs/differences.md#moving-quirks)",
              doc="ORCA steps after which a round is abandoned (the path then ends there)"),
        Param(name="jitter_m", default=1e-4, kind=float, low=0.0, unit="m",
              cite="walker (ORCA's symmetric deadlocks need seeded jitter, docs/model.md#orca)",
              doc="seeded perturbation of preferred velocities that breaks symmetric deadlocks"),
        Param(name="conversion", default="in_step", kind=str,
              choices=("in_step", "authors", "recorded"),
              cite="docs/model.md#orca; docs/differences.md#exp4-paths",
              doc="in_step: turn-then-walk, obstacles advance once per user entry (recommended); "
                  "authors: obstacles advance once per turn entry (their desync bug); "
                  "recorded: one entry per ORCA step, heading = direction of motion"),
        Param(name="obstacle_geometry", default="polygon", kind=str, choices=("polygon", "none"),
              cite="docs/model.md#orca (polygon: the paper's text); docs/differences.md#exp4-geometry "
                   "(none: the authors' on-line ORCA agents have no vertices)",
              doc="polygon: the virtual moving obstacles are polygons every controller and reset "
                  "policy sees; none: they move (and count as virtual contacts) but have no "
                  "geometry, as in the authors' Experiment 4"),
    )
}

FILE_PATH_PARAMS: dict[str, Param] = {
    p.name: p
    for p in (
        Param(name="file", default="", kind=str, cite="docs/model.md#file-paths (the authors' FILE model)",
              doc="CSV of x,y waypoints (relative to the world file), expanded turn-then-walk"),
    )
}

# OpenRDW's generators (github.com/yaoling1997/OpenRDW, OpenRDW/Assets/OpenRDW/Scripts/
# Movement/VirtualPathGenerator.cs: the path seeds; Others/GlobalConfiguration.cs: the 400 m
# generatedPathLength and the 20 waypoints of the circles; docs/model.md#openrdw-paths)
def _length(doc: str) -> Param:
    return Param(name="length_m", default=400.0, kind=float, low=0.0, low_open=True,
                 high=10_000.0, unit="m",
                 cite="OpenRDW Others/GlobalConfiguration.cs (generatedPathLength = 400); "
                      "docs/model.md#openrdw-paths",
                 doc=doc)


def _leg(name: str, default: float, doc: str) -> Param:
    return Param(name=name, default=default, kind=float, low=0.0, low_open=True, high=1000.0,
                 unit="m", cite="OpenRDW Movement/VirtualPathGenerator.cs (the path seed's distance "
                                "distribution); docs/model.md#openrdw-paths",
                 doc=doc)


def _turn(name: str, default: float, doc: str) -> Param:
    return Param(name=name, default=default, kind=float, low=0.0, high=180.0, unit="deg",
                 cite="OpenRDW Movement/VirtualPathGenerator.cs (the path seed's angle "
                      "distribution); docs/model.md#openrdw-paths",
                 doc=doc)


def _chords() -> Param:
    return Param(name="chords", default=20, kind=int, low=3, high=10_000,
                 cite="OpenRDW Others/GlobalConfiguration.cs (pathCircleWaypointNum = 20); "
                      "docs/model.md#openrdw-paths",
                 doc="chords (straight legs) per circle")


OPENRDW_PATH_PARAMS: dict[str, dict[str, Param]] = {
    "random_turn": {p.name: p for p in (
        _length("path length; the last leg is shortened to land on it"),
        _leg("min_leg_m", 2.0, "shortest leg (legs ~ U[min_leg_m, max_leg_m])"),
        _leg("max_leg_m", 8.0, "longest leg"),
        _turn("max_turn_deg", 180.0, "turns ~ U[-max_turn_deg, max_turn_deg]"),
    )},
    "turn_90": {p.name: p for p in (
        _length("path length; the last leg is shortened to land on it"),
        _leg("min_leg_m", 2.0, "shortest leg (legs ~ U[min_leg_m, max_leg_m])"),
        _leg("max_leg_m", 8.0, "longest leg"),
        _turn("turn_deg", 90.0, "every turn is turn_deg, left or right with probability 1/2"),
    )},
    "straight": {p.name: p for p in (
        _length("length of the straight line"),
    )},
    "sawtooth": {p.name: p for p in (
        _length("path length; the last leg is shortened to land on it"),
        _leg("leg_m", 5.0, "length of every leg (OpenRDW's zigLength)"),
        _turn("turn_deg", 140.0, "turns of turn_deg alternating right, left, right, ... "
              "(OpenRDW's zagAngle)"),
    )},
    "circle": {p.name: p for p in (
        _length("circumference of the circle (radius length_m / 2π); the chords walk a little "
                "less (398.4 m of 400 with 20 chords)"),
        _chords(),
    )},
    "figure_eight": {p.name: p for p in (
        _length("circumference of the two circles together (each of radius length_m / 4π)"),
        _chords(),
    )},
}
"""Parameter tables of OpenRDW's path generators (``path.model: random_turn`` ...)."""

REPLAY_PARAMS: dict[str, Param] = {
    p.name: p
    for p in (
        Param(name="file", default="", kind=str,
              cite="docs/model.md#replay (OpenRDW's RealUserPath, Movement/MovementManager.cs)",
              doc="CSV of x,y,t rows (metres, seconds; relative to the world file): the recorded "
                  "walk"),
        Param(name="pause_speed_mps", default=0.1, kind=float, low=0.0, unit="m/s",
              cite="walker (docs/model.md#replay; OpenRDW follows every sample)",
              doc="a frame that moves slower than this from the last walked position is a "
                  "standing entry (the recording's pauses and its jitter while standing)"),
        Param(name="placement", default="start", kind=str, choices=("start", "recorded"),
              cite="docs/model.md#replay (start: OpenRDW's alignToInitialForward, "
                   "Movement/MovementManager.cs GetRealWaypoints)",
              doc="start: laid from the trial's virtual start pose, its first step along the "
                  "start heading; recorded: walked where it was recorded"),
    )
}

PATH_MODEL_PARAMS: dict[str, dict[str, Param]] = {
    "waypoints": WAYPOINT_PARAMS,
    "orca": ORCA_PARAMS,
    "file": FILE_PATH_PARAMS,
    **OPENRDW_PATH_PARAMS,
    "replay": REPLAY_PARAMS,
}

# --- the rules of the frame loop (world file ``simulation:``) -----------------------------------
CONTACT_MODES = ("body", "centre")
FACING_NORMALS = ("corner", "line")
MOVING_PAUSE_MODES = ("bounded", "authors")
ARITHMETIC_MODES = ("float64", "authors")

SIMULATION_PARAMS: dict[str, Param] = {
    p.name: p
    for p in (
        Param(name="contact", default="body", kind=str, choices=CONTACT_MODES,
              cite="docs/model.md#contact (body; centre: pasumi@c942b8e src/user_state.cpp)",
              doc="what must stay clear of physical walls and obstacles: the whole body circle "
                  "(a step that would make it overlap one is undone and starts a reset) or only "
                  "its centre (the authors' check; the body may overlap walls)"),
        Param(name="facing_normal", default="corner", kind=str, choices=FACING_NORMALS,
              cite="docs/model.md#facing (corner; line: pasumi@c942b8e src/user.cpp)",
              doc="'away from the nearest edge' for the reset trigger, R2FD and the reset escape: "
                  "from the nearest point of the edge (corner) or the edge's infinite line (line)"),
        Param(name="reset_escape", default=True, kind=bool,
              cite="docs/model.md#escape (walker); off in the authors' code",
              doc="replace a reset direction in which the user cannot take a step (or faces a "
                  "nearby edge at once) by the nearest direction that works"),
        Param(name="moving_pause", default="bounded", kind=str, choices=MOVING_PAUSE_MODES,
              cite="docs/model.md#moving-pause (bounded; authors: restart at every reset start, "
                   "pasumi@c942b8e src/obstacle.cpp)",
              doc="physical moving obstacles pause at each reset start; bounded: they stand "
                  "still at most MOVING_MAX_STILL_PAUSES pauses in a row, then walk on; authors: "
                  "the pause restarts at every reset start, for ever"),
        Param(name="arithmetic", default="float64", kind=str, choices=ARITHMETIC_MODES,
              cite="docs/model.md#arithmetic (authors: the float32 of github.com/pasumi/pasumi "
                   "at 8273d1e)",
              doc="how exact ties are broken: float64 (walker's arithmetic) or authors (R2FD's "
                  "directions and losses, Vis-Poly's slice areas and the path expansion in the "
                  "authors' float32, so that near-ties go the way their simulator breaks them)"),
    )
}

ESCAPE_LOOKAHEAD_STEPS = 2.0
"""The reset escape checks positions up to this many of the user's largest steps (virtual step x
MAX_TRANSLATION_GAIN) along a direction (walker; docs/model.md#escape)."""
ESCAPE_REPEAT_RAD = math.radians(10.0)
"""A reset of a chain (each starting within the escape's look-ahead of where the one before
started) whose policy direction is within this angle of one the chain has already taken repeats
itself: only then does the escape also turn it away from the nearby edges (docs/model.md#escape).
The 2:1 turn's chain alternates between two directions that drift by (g − 0.5)·4.5° per reset
(g the controller's rotation gain, at most 1.24: ≤ 6.7° over two resets); a policy that looks at
the room repeats its direction to within a degree or two."""
ESCAPE_CHAIN_MAX = 8
"""Directions of a chain kept to compare with (the latest ones)."""
ESCAPE_SEARCH_STEP_RAD = math.radians(1.0)
"""The escape tries directions rotated from the policy's in steps of this angle, nearest first."""
ESCAPE_CLEARANCE_TOL_M = 1e-6
"""A checked position must clear geometry by this much more than the body needs."""
MOVING_MAX_STILL_PAUSES = 3
"""``moving_pause: bounded``: a physical moving obstacle stands still at most this many pauses
(30 + reset frames each) in a row, restarts included, then walks on
(docs/model.md#moving-pause)."""
MOVING_WALK_AFTER_PAUSES = 1
"""... and walks at least this many pause lengths before it can pause again."""
CENTER_TOLERANCE_M = 1e-4
"""Tolerance of the maximum-inscribed-circle search for a room's default centre (shapely)."""

# --- geometry and resets (docs/model.md#geometry, docs/model.md#reset-execution) ---------------
NO_HIT_DISTANCE_M = 3.4028235e38
"""Distance reported by a ray cast that hits nothing (float32 max, docs/model.md#geometry)."""

CONTACT_MARGIN_M = 1e-6
"""Where the centre's signed distance to geometry is within this of a circle's radius, only
pymunk can tell whether the circle touches it, and the fused loop steps the space
(docs/model.md#fused-loop); farther in or out the answer is certain. pymunk reports a circle's
contact exactly within its radius (none at 1e-12 m beyond, also right after a contact:
tests/test_physics.py), so this margin covers the rounding of both distance computations and of
pymunk's positions by orders of magnitude for any coordinates below 10^8 m
(tests/test_contacts.py compares the two every frame)."""
INDEX_MIN_STATIC_EDGES = 150
"""Environments with at least this many static edges answer visibility polygons, ray casts and
nearest-edge queries through :mod:`walker.geometry.visindex` (same results); smaller ones keep the
plain sweeps, which are faster there (docs/visindex.md#speed)."""

R2FD_DIRECTIONS = 20
"""Candidate reset directions of R2FD, at k·18° in the world frame (docs/model.md#r2fd)."""

R2FD_FACING_EPS = 1e-4
"""R2FD keeps directions with d·n >= this (pointing away from the nearest edge, docs/model.md#r2fd)."""

VIRTUAL_PAUSE_EXTRA_FRAMES = 1
"""Virtual moving obstacles pause reset_frames + 1 frames at each reset start (docs/model.md#moving-pause)."""

PHYSICAL_PAUSE_EXTRA_FRAMES = 30
"""Physical moving obstacles pause 30 + reset_frames frames at each reset start
(docs/model.md#moving-pause)."""

POST_DYNAMIC_RESET_FRAMES = 10
"""No new trigger for this many frames after a reset caused by a moving obstacle (docs/model.md#facing)."""

MOVING_OBSTACLE_SIDES = 8
"""Sides of the regular polygon that stands for a moving circle (the authors' 8-gon,
docs/model.md#moving-obstacles)."""

MAX_SAMPLING_TRIES = 100_000
"""Rejection samplers (start poses, waypoints, goals) give up with an error after this many draws."""

MAX_PLACEMENT_TRIES = 10_000
"""OpenRDW's paths and the replay: virtual start poses tried before a path that does not fit in
the virtual room is an error (docs/model.md#openrdw-paths)."""

MAX_RESETS_WITHOUT_PROGRESS = 100
"""Watchdog: a trial whose user resets this many times in a row without consuming a path entry
is ended with status ``stuck`` instead of looping forever (walker; the authors' loop can hang)."""

DEFAULT_SEED = 0

AUTHORS_SEED = 3226288
"""``config::SEED`` of the authors' runs, the ``srand`` seed of their C ``rand()`` stream
(github.com/pasumi/pasumi, ``src/config.cpp`` at 1978288; docs/model.md#c-rand)."""

TWO_PI = 2.0 * math.pi
