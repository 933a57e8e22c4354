"""Off-screen pictures of a walk: two panels (physical, virtual) per frame, drawn from a trace.

Rendering never hooks into the simulation loop. :func:`record_walk` runs one trial with tracing on
(:class:`walker.simulation.sim.SimOptions` ``trace=True``), which changes no result; everything drawn is then
recomputed from the trace rows with pure functions: the visibility polygons
(:func:`walker.geometry.visibility.visibility_polygon`, moving obstacles where the trace has them) and,
for controllers whose module defines ``explain_frame`` (Vis-Poly), the active virtual slice and the
matched physical slice. Frames are drawn with Pillow on an in-memory RGB image (no window, no
files) and returned as H×W×3 ``uint8`` arrays; :mod:`walker.pictures.gif` writes them.

Both panels map metres to pixels at one and the same scale (equal for x and y, y pointing up), so
the physical room is drawn at its true size next to the virtual one; :meth:`Layout.to_pixel` is that
map, so tests can look up the pixel of a world point. A frame shows walls and obstacles, moving
obstacles, the visibility polygons (physical blue, virtual red, as in the paper's figures), Vis-Poly's
slices (yellow) and steering direction (green), the trails since the first frame drawn, a × where
each reset started, the user's circle with its heading and (physical) reset buffer, a RESET flag
while a reset runs, and a caption (time, resets so far, current gains), legend and scale bar.

With several users in the room (docs/model.md#users) :func:`record_walk` keeps every user's traced
result; the physical panel draws every user still in the room in their own colour
(:func:`user_colours`) with their trail, resets and reset buffer, and the virtual panel, the
visibility polygons and the slices are those of one shown user, whose physical visibility polygon
has the other users' bodies in it (their moving-obstacle centres in the shown user's trace). A
user who has finished their path has left the room and is no longer drawn. One user is drawn
exactly as before. All colours are in :data:`COLOURS`.
"""

from __future__ import annotations

import logging
import math
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from walker.errors import ConfigError
from walker.geometry.visibility import visibility_polygon
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.sim import BatchSimulation, SimOptions, TrialResult
from walker.types import Pose
from walker.world import Environment, World, regular_polygon

__all__ = [
    "COLOURS",
    "PALETTE",
    "DEFAULT_SIZE",
    "Walk",
    "Panel",
    "Layout",
    "PanelState",
    "FrameState",
    "RenderInfo",
    "USER_COLOURS",
    "UserState",
    "user_colours",
    "record_walk",
    "parse_size",
    "make_layout",
    "frame_indices",
    "frame_state",
    "draw_frame",
    "iter_frames",
    "render_walk",
    "real_time_fps",
    "explainer",
]

logger = logging.getLogger(__name__)

# --- colours: the only place they are chosen (tests read them from here) -----------------------
# Opaque RGB only, so a GIF needs no more than these (PALETTE): the "fill" colours are the blue /
# red / yellow of the paper's figures already blended over white.
COLOURS: Mapping[str, tuple[int, int, int]] = MappingProxyType({
    "background": (255, 255, 255),    # walkable space
    "outside": (232, 232, 232),       # around the boundary
    "wall": (0, 0, 0),                # boundary edges
    "obstacle": (70, 70, 70),         # static obstacles (paper: black shapes)
    "moving": (140, 140, 140),        # moving obstacles
    "moving_edge": (40, 40, 40),
    "physical_fill": (196, 216, 250),  # physical visibility polygon (blue, paper Fig. 1)
    "physical_edge": (40, 90, 215),
    "physical_trail": (25, 60, 160),
    "virtual_fill": (250, 206, 206),   # virtual visibility polygon (red)
    "virtual_edge": (210, 45, 45),
    "virtual_trail": (150, 25, 25),
    "slice_fill": (255, 226, 90),      # Vis-Poly active / matched slice (paper: yellow)
    "slice_edge": (205, 150, 0),
    "steer": (0, 150, 60),             # Vis-Poly steering direction
    "user": (255, 140, 0),             # the user's circle
    "user_edge": (0, 0, 0),
    "heading": (0, 0, 0),
    "buffer": (120, 120, 120),         # reset buffer circle (radius + buffer), dashed
    "reset_mark": (230, 0, 0),         # × where a reset started
    "reset_flag": (230, 0, 0),         # "RESET" while one runs
    "reset_text": (255, 255, 255),
    "text": (0, 0, 0),
    "caption_bg": (255, 255, 255),
    # several users (docs/model.md#users): each user's circle and physical trail (USER_COLOURS);
    # user 0's circle is "user", as with one user; the virtual trail stays red
    "user_1": (150, 80, 210),          # purple
    "user_2": (0, 175, 175),           # teal
    "user_3": (225, 60, 160),          # magenta
    "user_4": (150, 95, 40),           # brown
    "user_5": (150, 200, 40),          # lime
    "user_trail_0": (185, 95, 0),      # dark orange
    "user_trail_1": (100, 40, 150),
    "user_trail_2": (0, 115, 115),
    "user_trail_3": (160, 25, 105),
    "user_trail_4": (100, 60, 20),
    "user_trail_5": (90, 130, 15),
})
"""Named RGB colours of every drawn element."""

USER_COLOURS: tuple[tuple[str, str], ...] = tuple(
    ("user" if u == 0 else f"user_{u}", f"user_trail_{u}") for u in range(6))
"""With several users: the :data:`COLOURS` names of user u's circle and physical trail are
``USER_COLOURS[u % len(USER_COLOURS)]``. One user keeps the single-user look ("user" and
"physical_trail")."""

PALETTE: tuple[tuple[int, int, int], ...] = tuple(dict.fromkeys(COLOURS.values()))
"""The distinct colours of :data:`COLOURS`: every pixel of a frame is one of them."""

_ONE_USER_PALETTE = tuple(dict.fromkeys(
    v for k, v in COLOURS.items() if not (k.startswith("user_") and k != "user_edge")))
# what a single user's clip is drawn with (its GIF's colour table, as before several users)


def user_colours(user: int) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
    """RGB of user ``user``'s circle and physical trail in a picture of several users.

    >>> user_colours(0)[0] == COLOURS["user"] and user_colours(6) == user_colours(0)
    True
    """
    fill, trail = USER_COLOURS[int(user) % len(USER_COLOURS)]
    return COLOURS[fill], COLOURS[trail]

DEFAULT_SIZE = (800, 400)
"""Frame width and height in pixels."""

_MIN_SIZE, _MAX_SIZE = (160, 80), (4096, 4096)
_MARGIN_FRAC = 0.04  # panel margin, fraction of the panel's shorter side
_HEADING_TICK = 1.6  # heading tick length in user radii (from the centre)
_STEER_ARROW_M = 1.2  # steering arrow beyond the user's circle
_TRAIL_PX = 2
_SCALE_BAR_PX = 90  # target length of the scale bar
_BUFFER_DASHES = 12
_SCALE_BAR_CHOICES_M = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0)
_COL = {c: i for i, c in enumerate(TRACE_COLUMNS)}
_MODE_RESET = 2


# --- what is drawn --------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class Walk:
    """One traced trial, ready to draw.

    ``result`` is the shown user's (whose virtual world is drawn), ``results`` every user's in
    user order (one user: just ``result``). With several users ``world`` is the world the trial
    ran in (:attr:`BatchSimulation.world`): its physical environment holds the other users'
    bodies as the last moving obstacles, as each result's ``moving_trace`` does. ``explain`` is the
    controller's ``explain_frame`` (None: no slices); ``params`` its resolved parameters, passed
    to ``explain``.
    """

    world: World
    result: TrialResult
    controller_name: str
    params: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    explain: Callable[..., Any] | None = None
    results: tuple[TrialResult, ...] = ()

    def __post_init__(self) -> None:
        if not self.results:
            object.__setattr__(self, "results", (self.result,))
        elif not any(r is self.result for r in self.results):
            raise ValueError("the shown result must be one of the walk's results")

    @property
    def n_frames(self) -> int:
        """Frames of the shown user's trace (the clip ends when they finish)."""
        return 0 if self.result.trace is None else len(self.result.trace)

    @property
    def users(self) -> int:
        """Users who shared the physical room."""
        return len(self.results)

    @property
    def user(self) -> int:
        """The shown user."""
        return self.result.user


def explainer(controller: object) -> Callable[..., Any] | None:
    """The ``explain_frame`` function of a controller's module, or None if it has none.

    Contract (``controllers.vispoly.explain_frame``): ``explain_frame(world, physical_pose,
    virtual_pose, *, physical_moving=None, virtual_moving=None, **params)`` with :class:`Pose`
    arguments and (K, 2) moving-obstacle centres, returning an object with (some of) the
    attributes ``physical_polygon``, ``virtual_polygon``, ``virtual_slice`` and
    ``physical_slice`` ((3, 2) triangles) and ``steer_direction`` ((2,) physical vector).
    """
    module = sys.modules.get(type(controller).__module__)
    fn = getattr(module, "explain_frame", None)
    return fn if callable(fn) else None


def record_walk(world: World, controller, *, path: int, seed: int,
                options: SimOptions | None = None, user: int = 0) -> Walk:
    """Simulate trial ``path`` of ``world`` with tracing on (the same trial ``walker run`` runs).

    Parameters
    ----------
    world : World
    controller : walker.simulation.experiment.ControllerSpec
        Built with the world's settings, then its overrides, as ``walker run`` does.
    path, seed : int
        Path index and run seed.
    options : SimOptions, optional
        Loop switches; ``trace`` is forced on; ``users`` (default: the world's ``user.count``)
        users share the physical room (docs/model.md#users).
    user : int
        The user whose virtual world is shown (``Walk.result``), 0 .. users-1.

    Raises
    ------
    ConfigError
        ``user`` is not one of the trial's users.
    """
    ctrl, policy = controller.build(world)
    opts = replace(options or SimOptions(), trace=True)
    sim = BatchSimulation(world, ctrl, policy, seed=seed, n_slots=1, options=opts)
    n = sim.users
    if isinstance(user, bool) or not isinstance(user, int | np.integer) or not 0 <= user < n:
        raise ConfigError(f"user {user!r} is not in the trial: it has {n} user"
                          f"{'s' if n > 1 else ''} (0..{n - 1})")
    results = tuple(sorted(sim.run([int(path)]), key=lambda r: r.user))
    return Walk(world=sim.world if n > 1 else world, result=results[int(user)], results=results,
                controller_name=ctrl.name, params=MappingProxyType(dict(ctrl.params)),
                explain=explainer(ctrl))


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class PanelState:
    """One environment at one frame. Arrays are world coordinates (m)."""

    pose: np.ndarray
    """(3,) x, y, heading (rad)."""
    moving_centres: np.ndarray | None = None
    """(K, 2) moving-obstacle centres, None for none."""
    polygon: np.ndarray | None = None
    """(N, 2) visibility polygon, None when not available."""
    slice: np.ndarray | None = None
    """(3, 2) highlighted slice (observer, v_i, v_{i+1})."""
    trail: np.ndarray | None = None
    """(T, 2) walked positions, oldest first."""
    reset_points: np.ndarray | None = None
    """(R, 2) positions where resets started."""
    steer_direction: np.ndarray | None = None
    """(2,) direction the controller steers to (drawn as an arrow)."""
    others: tuple[UserState, ...] = ()
    """The other users in this environment (the physical room of a trial of several users)."""


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class UserState:
    """Another user of the room at one frame (drawn in their colour, :func:`user_colours`)."""

    user: int
    pose: np.ndarray
    """(3,) x, y, heading (rad)."""
    trail: np.ndarray | None = None
    """(T, 2) walked positions, oldest first."""
    reset_points: np.ndarray | None = None
    """(R, 2) positions where their resets started."""
    resetting: bool = False


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class FrameState:
    """Everything :func:`draw_frame` draws for one frame."""

    physical: PanelState
    virtual: PanelState
    caption: str = ""
    resetting: bool = False
    users: int = 1
    """Users in the room: with more than one, every user has their own colour."""
    user: int = 0
    """The shown user (whose poses ``physical.pose`` and ``virtual.pose`` are)."""


# --- layout -----------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class Panel:
    """Where one environment goes in the frame: a pixel box and the world → pixel map."""

    left_px: int
    top_px: int
    width_px: int
    height_px: int
    scale_px_per_m: float
    x0_px: float
    """Pixel x of world x = 0."""
    y0_px: float
    """Pixel y of world y = 0 (pixel y grows downwards, world y upwards)."""

    def to_pixel(self, xy) -> np.ndarray:
        """Pixel coordinates (column, row) of world points ``xy`` (..., 2), as floats."""
        p = np.asarray(xy, dtype=np.float64)
        out = np.empty_like(p)
        out[..., 0] = self.x0_px + self.scale_px_per_m * p[..., 0]
        out[..., 1] = self.y0_px - self.scale_px_per_m * p[..., 1]
        return out


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class Layout:
    """A frame's geometry for one world: two panels, a caption strip, the static background."""

    world: World
    width_px: int
    height_px: int
    physical: Panel
    virtual: Panel
    caption_top_px: int
    font_px: int
    background: Image.Image
    """Walls and static obstacles, drawn once (never modified; frames start from a copy)."""

    def panel(self, space: str) -> Panel:
        if space not in ("physical", "virtual"):
            raise ValueError(f"space must be 'physical' or 'virtual', got {space!r}")
        return self.physical if space == "physical" else self.virtual

    def to_pixel(self, space: str, xy) -> np.ndarray:
        """Pixel coordinates (column, row) of world points ``xy`` (..., 2) in panel ``space``.

        Row and column index the frame array as ``frame[row, column]`` after rounding down.
        """
        return self.panel(space).to_pixel(xy)


def parse_size(text: str) -> tuple[int, int]:
    """``"800x400"`` → ``(800, 400)`` (width, height in pixels), checked against sane limits.

    >>> parse_size("640x320")
    (640, 320)
    """
    w, sep, h = str(text).lower().replace("×", "x").partition("x")
    try:
        size = (int(w), int(h)) if sep else None
    except ValueError:
        size = None
    if size is None:
        raise ConfigError(f"size must be WIDTHxHEIGHT in pixels (e.g. 800x400), got {text!r}")
    _check_size(size)
    return size


def _check_size(size) -> tuple[int, int]:
    w, h = (int(v) for v in size)
    if not (_MIN_SIZE[0] <= w <= _MAX_SIZE[0] and _MIN_SIZE[1] <= h <= _MAX_SIZE[1]):
        raise ConfigError(f"size must be from {_MIN_SIZE[0]}x{_MIN_SIZE[1]} to "
                          f"{_MAX_SIZE[0]}x{_MAX_SIZE[1]} pixels, got {w}x{h}")
    return w, h


def make_layout(world: World, size: tuple[int, int] = DEFAULT_SIZE, *,
                slices: bool = False, users: int = 1, user: int = 0) -> Layout:
    """Two side-by-side panels (physical left, virtual right) over a caption strip.

    Both panels use one scale (metres to pixels, equal in x and y), so the two environments can be
    compared at a glance; each panel is as wide as its environment needs, and the leftover width
    is shared. The caption strip holds the status line, a one-line legend (with the slice and
    steering entries when ``slices``; with ``users`` > 1 the users' colours and the shown
    ``user``'s trails) and the scale bar.
    """
    w, h = _check_size(size)
    font_px = max(9, min(18, h // 26))
    line_h = font_px + 5
    title_h = font_px + 6
    caption_h = 2 * line_h + 2
    panel_h = h - caption_h
    margin = max(3.0, _MARGIN_FRAC * min(w / 2, panel_h))
    envs = (world.physical, world.virtual)
    widths = [max(e.bounds[2] - e.bounds[0], 1e-9) for e in envs]
    heights = [max(e.bounds[3] - e.bounds[1], 1e-9) for e in envs]
    inner_h = panel_h - title_h - 2 * margin
    scale = min((w - 4 * margin) / sum(widths), inner_h / max(heights))
    extra = (w - 4 * margin - scale * sum(widths)) / 2
    left_w = int(round(scale * widths[0] + 2 * margin + extra))
    panels = []
    for i, env in enumerate(envs):
        left, width = (0, left_w) if i == 0 else (left_w, w - left_w)
        x0, y0, x1, y1 = env.bounds
        cx = left + width / 2
        cy = title_h + margin + inner_h / 2
        panels.append(Panel(left_px=left, top_px=0, width_px=width, height_px=panel_h,
                            scale_px_per_m=scale, x0_px=cx - scale * (x0 + x1) / 2,
                            y0_px=cy + scale * (y0 + y1) / 2))
    phys, virt = panels
    image = Image.new("RGB", (w, h), COLOURS["caption_bg"])
    draw = _drawer(image)
    font = _font(font_px)
    for name, panel, env in (("physical", phys, world.physical), ("virtual", virt, world.virtual)):
        draw.rectangle(_box(panel), fill=COLOURS["outside"])
        draw.polygon(_flat(panel.to_pixel(env.boundary)), fill=COLOURS["background"])
        _draw_static(draw, panel, env, walls=False)
        draw.text((panel.left_px + 4, 2), name, fill=COLOURS["text"], font=font)
    draw.line([(left_w, 0), (left_w, panel_h)], fill=COLOURS["wall"], width=1)
    caption_top = panel_h + 1
    bar_right = _scale_bar(draw, scale, w - 6, caption_top + line_h + line_h // 2, font)
    _legend(draw, 4, caption_top + line_h, font_px, bar_right - 12, slices=slices, users=users,
            user=user)
    return Layout(world=world, width_px=w, height_px=h, physical=phys, virtual=virt,
                  caption_top_px=caption_top, font_px=font_px, background=image)


# --- frame states from a trace ----------------------------------------------------------------
def frame_indices(n_frames: int, *, start_frame: int = 0, frames: int | None = None,
                  stride: int = 1) -> range:
    """Trace rows drawn: ``start_frame``, ``start_frame + stride``, … (at most ``frames`` of them).

    The range stops at the end of the trial, so it may hold fewer than ``frames`` rows.

    >>> list(frame_indices(10, start_frame=2, frames=3, stride=3))
    [2, 5, 8]
    >>> len(frame_indices(10, start_frame=8, frames=5, stride=1))
    2
    """
    for name, v, low in (("start_frame", start_frame, 0), ("stride", stride, 1)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low:
            raise ConfigError(f"{name} must be an integer >= {low}, got {v!r}")
    if frames is not None and (isinstance(frames, bool) or not isinstance(frames, int | np.integer)
                               or frames < 1):
        raise ConfigError(f"frames must be a positive integer, got {frames!r}")
    if start_frame >= n_frames:
        raise ConfigError(f"start_frame {start_frame} is beyond the trial, which has "
                          f"{n_frames} frames (0..{n_frames - 1})")
    stop = n_frames if frames is None else min(n_frames, start_frame + frames * stride)
    return range(start_frame, stop, stride)


def frame_state(walk: Walk, index: int, *, trail_from: int = 0) -> FrameState:
    """What to draw at trace row ``index``; trails and reset marks start at row ``trail_from``."""
    trace = walk.result.trace
    if trace is None:
        raise ValueError("the walk has no trace (record it with record_walk)")
    if not 0 <= trail_from <= index < len(trace):
        raise ValueError(f"need 0 <= trail_from <= index < {len(trace)}, got {trail_from}, {index}")
    row = trace[index]
    world = walk.world
    moving = walk.result.moving_trace or {}
    pm = moving["physical"][index] if "physical" in moving else None
    vm = moving["virtual"][index] if "virtual" in moving else None
    phys = row[[_COL["phys_x"], _COL["phys_y"], _COL["phys_heading_rad"]]]
    virt = row[[_COL["virt_x"], _COL["virt_y"], _COL["virt_heading_rad"]]]
    resetting = int(row[_COL["mode"]]) == _MODE_RESET
    window = trace[trail_from:index + 1]
    started = window[:, _COL["reset_started"]] > 0
    explained = None
    if walk.explain is not None and not resetting:
        try:
            explained = walk.explain(
                world, _pose(phys), _pose(virt), physical_moving=pm, virtual_moving=vm,
                **walk.params)
        except ValueError as e:  # e.g. an observer on an obstacle edge: draw without slices
            logger.debug("frame %d: explain_frame failed: %s", index, e)
    p_poly = _attr(explained, "physical_polygon")
    v_poly = _attr(explained, "virtual_polygon")
    if p_poly is None:
        p_poly = _visibility(world.physical, phys, pm, index)
    if v_poly is None:
        v_poly = _visibility(world.virtual, virt, vm, index,
                             include_moving=not world.virtual_moving_hidden)
    n_resets = int(np.count_nonzero(trace[:index + 1, _COL["reset_started"]]))
    g_r, g_t, k = row[_COL["g_r"]], row[_COL["g_t"]], row[_COL["curvature_rad_per_s"]]
    who = f"user {walk.user} of {walk.users} · " if walk.users > 1 else ""
    caption = (f"{walk.controller_name} · path {walk.result.path} · {who}"
               f"t = {row[_COL['t_s']]:.1f} s · "
               f"resets {n_resets} · g_r {g_r:.2f} g_t {g_t:.2f} κ {k:+.3f} rad/s")
    return FrameState(
        physical=PanelState(
            pose=phys, moving_centres=pm, polygon=p_poly,
            slice=_attr(explained, "physical_slice"),
            trail=window[:, [_COL["phys_x"], _COL["phys_y"]]],
            reset_points=window[started][:, [_COL["phys_x"], _COL["phys_y"]]],
            steer_direction=_attr(explained, "steer_direction"),
            others=_others(walk, index, trail_from)),
        virtual=PanelState(
            pose=virt, moving_centres=vm, polygon=v_poly,
            slice=_attr(explained, "virtual_slice"),
            trail=window[:, [_COL["virt_x"], _COL["virt_y"]]],
            reset_points=window[started][:, [_COL["virt_x"], _COL["virt_y"]]]),
        caption=caption, resetting=resetting, users=walk.users, user=walk.user)


def _others(walk: Walk, index: int, trail_from: int) -> tuple[UserState, ...]:
    """The other users still in the room at trace row ``index`` (all traces of a trial start at
    its frame 0; a user who has finished their path has left the room and is not drawn)."""
    out = []
    xy = [_COL["phys_x"], _COL["phys_y"]]
    for r in walk.results:
        if r is walk.result or r.trace is None or index >= len(r.trace):
            continue
        window = r.trace[trail_from:index + 1]
        started = window[:, _COL["reset_started"]] > 0
        row = r.trace[index]
        out.append(UserState(user=r.user, pose=row[xy + [_COL["phys_heading_rad"]]],
                             trail=window[:, xy], reset_points=window[started][:, xy],
                             resetting=int(row[_COL["mode"]]) == _MODE_RESET))
    return tuple(out)


def _pose(p: np.ndarray) -> Pose:
    return Pose(x_m=float(p[0]), y_m=float(p[1]), heading_rad=float(p[2]))


def _attr(obj, name: str) -> np.ndarray | None:
    v = getattr(obj, name, None) if obj is not None else None
    return None if v is None else np.asarray(v, dtype=np.float64)


def _visibility(env: Environment, pose: np.ndarray, centres, index: int,
                include_moving: bool = True) -> np.ndarray | None:
    try:
        return visibility_polygon(env, pose[:2], moving_centres=centres,
                                  include_moving=include_moving)
    except ValueError as e:  # the observer is not in the free space (a virtual overlap)
        logger.debug("frame %d: no visibility polygon: %s", index, e)
        return None


# --- drawing ------------------------------------------------------------------------------------
def draw_frame(layout: Layout, state: FrameState) -> np.ndarray:
    """Draw one frame: returns an (H, W, 3) uint8 array, every pixel a :data:`COLOURS` colour."""
    image = layout.background.copy()
    draw = _drawer(image)
    world = layout.world
    user = world.user
    several = state.users > 1
    fill = user_colours(state.user)[0] if several else COLOURS["user"]
    for space, panel, env, ps in (("physical", layout.physical, world.physical, state.physical),
                                  ("virtual", layout.virtual, world.virtual, state.virtual)):
        s = panel.scale_px_per_m
        if ps.polygon is not None and len(ps.polygon) >= 3:
            draw.polygon(_flat(panel.to_pixel(ps.polygon)), fill=COLOURS[f"{space}_fill"])
        if ps.slice is not None:
            draw.polygon(_flat(panel.to_pixel(ps.slice)), fill=COLOURS["slice_fill"],
                         outline=COLOURS["slice_edge"])
        if ps.polygon is not None and len(ps.polygon) >= 3:
            pts = panel.to_pixel(ps.polygon)
            draw.line(_flat(np.vstack([pts, pts[:1]])), fill=COLOURS[f"{space}_edge"], width=1)
        _draw_static(draw, panel, env, walls=True)
        if ps.moving_centres is not None:
            for m, c in zip(env.moving_obstacles, ps.moving_centres, strict=True):
                if m.motion == "user":  # another user's body: drawn as that user below
                    continue
                ring = regular_polygon(float(c[0]), float(c[1]), m.radius_m, m.sides)
                draw.polygon(_flat(panel.to_pixel(ring)), fill=COLOURS["moving"],
                             outline=COLOURS["moving_edge"])
        for o in ps.others:
            _trail(draw, panel, o.trail, user_colours(o.user)[1])
        trail = COLOURS[f"{space}_trail"]
        if several and space == "physical":
            trail = user_colours(state.user)[1]
        _trail(draw, panel, ps.trail, trail)
        for points in [o.reset_points for o in ps.others] + [ps.reset_points]:
            if points is None:
                continue
            arm = max(3.0, 0.2 * s)
            for x, y in panel.to_pixel(points):
                draw.line([(x - arm, y - arm), (x + arm, y + arm)], fill=COLOURS["reset_mark"],
                          width=2)
                draw.line([(x - arm, y + arm), (x + arm, y - arm)], fill=COLOURS["reset_mark"],
                          width=2)
        for o in ps.others:
            ox, oy = panel.to_pixel(o.pose[:2])
            _dashed_circle(draw, ox, oy, user.trigger_distance_m * s, COLOURS["buffer"])
            _user_circle(draw, ox, oy, float(o.pose[2]), user.radius_m * s,
                         user_colours(o.user)[0], o.resetting)
        x, y = panel.to_pixel(ps.pose[:2])
        if space == "physical":
            _dashed_circle(draw, x, y, user.trigger_distance_m * s, COLOURS["buffer"])
        r = user.radius_m * s
        _user_circle(draw, x, y, float(ps.pose[2]), r, fill, state.resetting)
        if ps.steer_direction is not None:
            d = np.asarray(ps.steer_direction, dtype=np.float64)
            n = float(np.hypot(d[0], d[1]))
            if n > 0:  # from the circle's edge outwards, so the user does not hide it
                ux, uy = d[0] / n, -d[1] / n
                reach = r + _STEER_ARROW_M * s
                _arrow(draw, x + r * ux, y + r * uy, x + reach * ux, y + reach * uy,
                       COLOURS["steer"], width=3, head=max(5.0, 0.25 * s))
    font = _font(layout.font_px)
    if state.resetting:
        p = layout.physical
        tw = draw.textlength("RESET", font=font)
        x1, y0 = p.left_px + p.width_px - 4, 2
        draw.rectangle([x1 - tw - 8, y0, x1, y0 + layout.font_px + 4], fill=COLOURS["reset_flag"])
        draw.text((x1 - tw - 4, y0 + 1), "RESET", fill=COLOURS["reset_text"], font=font)
    if state.caption:
        _text(draw, 4, layout.caption_top_px + (layout.font_px + 5) / 2, state.caption, font)
    return np.asarray(image)


def _trail(draw, panel: Panel, trail: np.ndarray | None, colour) -> None:
    if trail is not None and len(trail) >= 2:
        draw.line(_flat(panel.to_pixel(trail)), fill=colour, width=_TRAIL_PX, joint="curve")


def _user_circle(draw, x: float, y: float, heading: float, r: float, fill,
                 resetting: bool) -> None:
    """A user's circle at pixel (x, y), radius ``r`` px, with the heading tick; ringed in the
    reset colour while the user turns on the spot."""
    if resetting:
        draw.ellipse([x - r, y - r, x + r, y + r], fill=fill, outline=COLOURS["reset_flag"],
                     width=3)
    else:
        draw.ellipse([x - r, y - r, x + r, y + r], fill=fill, outline=COLOURS["user_edge"],
                     width=1)
    hx, hy = math.cos(heading), -math.sin(heading)
    draw.line([(x, y), (x + _HEADING_TICK * r * hx, y + _HEADING_TICK * r * hy)],
              fill=COLOURS["heading"], width=2)


def _drawer(image: Image.Image) -> ImageDraw.ImageDraw:
    draw = ImageDraw.Draw(image)
    draw.fontmode = "1"  # no antialiasing: every pixel stays a palette colour
    return draw


def _flat(pts: np.ndarray) -> list[float]:
    return pts.ravel().tolist()


def _box(panel: Panel) -> list[int]:
    return [panel.left_px, panel.top_px, panel.left_px + panel.width_px - 1,
            panel.top_px + panel.height_px - 1]


def _draw_static(draw: ImageDraw.ImageDraw, panel: Panel, env: Environment, *, walls: bool) -> None:
    # the visibility fill covers edge pixels, so edges are drawn again on top of it
    for ring in env.obstacles:
        pts = panel.to_pixel(ring)
        if walls:
            draw.line(_flat(np.vstack([pts, pts[:1]])), fill=COLOURS["obstacle"], width=1)
        else:
            draw.polygon(_flat(pts), fill=COLOURS["obstacle"], outline=COLOURS["obstacle"])
    pts = panel.to_pixel(env.boundary)
    draw.line(_flat(np.vstack([pts, pts[:1]])), fill=COLOURS["wall"], width=2)


def _dashed_circle(draw, x: float, y: float, r: float, colour) -> None:
    step = 360.0 / _BUFFER_DASHES
    for k in range(_BUFFER_DASHES):
        draw.arc([x - r, y - r, x + r, y + r], k * step, k * step + step / 2, fill=colour, width=1)


def _arrow(draw, x0: float, y0: float, x1: float, y1: float, colour, *, head: float = 7.0,
           width: int = 2) -> None:
    draw.line([(x0, y0), (x1, y1)], fill=colour, width=width)
    a = math.atan2(y1 - y0, x1 - x0)
    for da in (2.6, -2.6):
        draw.line([(x1, y1), (x1 + head * math.cos(a + da), y1 + head * math.sin(a + da))],
                  fill=colour, width=width)


def _scale_bar(draw, scale_px_per_m: float, right_px: float, y_px: float, font) -> float:
    """A labelled scale bar ending at ``right_px``; returns its left end (label included)."""
    target = _SCALE_BAR_PX / scale_px_per_m
    length = max([c for c in _SCALE_BAR_CHOICES_M if c <= target] or [_SCALE_BAR_CHOICES_M[0]])
    x1 = right_px
    x0 = x1 - length * scale_px_per_m
    y = int(y_px)
    draw.line([(x0, y), (x1, y)], fill=COLOURS["text"], width=2)
    for xe in (x0, x1):
        draw.line([(xe, y - 4), (xe, y)], fill=COLOURS["text"], width=1)
    label = f"{length:g} m"
    tw = draw.textlength(label, font=font)
    _text(draw, x0 - tw - 5, y, label, font)
    return x0 - tw - 5


def _text(draw, x: float, y_mid: float, text: str, font) -> float:
    """Draw ``text`` vertically centred on ``y_mid``; returns the x after it."""
    top, bottom = font.getbbox("Ag")[1::2]
    draw.text((x, y_mid - (top + bottom) / 2), text, fill=COLOURS["text"], font=font)
    return x + draw.textlength(text, font=font)


def _legend(draw, x: float, top_px: float, font_px: int, max_x: float, *, slices: bool,
            users: int = 1, user: int = 0) -> None:
    """One line of swatches naming what is drawn; items that do not fit are left out."""
    font = _font(font_px)
    y = top_px + (font_px + 5) / 2
    r = max(3.0, 0.3 * font_px)
    gap = max(6.0, 0.7 * font_px)

    def fills(names):
        def swatch(x0):
            for k, name in enumerate(names):
                a = x0 + k * (2 * r + 2)
                draw.rectangle([a, y - r, a + 2 * r, y + r], fill=COLOURS[f"{name}_fill"],
                               outline=COLOURS[f"{name}_edge"])
            return x0 + len(names) * (2 * r + 2)
        return swatch

    def one_user(x0):
        draw.ellipse([x0, y - r, x0 + 2 * r, y + r], fill=COLOURS["user"],
                     outline=COLOURS["user_edge"])
        return x0 + 2 * r + 2

    def several_users(x0):
        for u in range(min(users, len(USER_COLOURS))):
            draw.ellipse([x0, y - r, x0 + 2 * r, y + r], fill=user_colours(u)[0],
                         outline=COLOURS["user_edge"])
            x0 += 2 * r + 2
        return x0

    def buffer(x0):
        _dashed_circle(draw, x0 + r + 1, y, r + 1, COLOURS["buffer"])
        return x0 + 2 * r + 4

    trails = (COLOURS["physical_trail"] if users == 1 else user_colours(user)[1],
              COLOURS["virtual_trail"])

    def trail(x0):
        for k, colour in enumerate(trails):
            draw.line([(x0, y - 2 + 4 * k), (x0 + 3 * r, y - 2 + 4 * k)], fill=colour, width=2)
        return x0 + 3 * r + 2

    def cross(x0):
        draw.line([(x0, y - r), (x0 + 2 * r, y + r)], fill=COLOURS["reset_mark"], width=2)
        draw.line([(x0, y + r), (x0 + 2 * r, y - r)], fill=COLOURS["reset_mark"], width=2)
        return x0 + 2 * r + 2

    def steer(x0):
        _arrow(draw, x0, y, x0 + 4 * r, y, COLOURS["steer"], head=r)
        return x0 + 4 * r + 2

    items = [(fills(("physical", "virtual")), "visible")]
    if slices:
        items += [(fills(("slice",)), "slices"), (steer, "steer")]
    items += [(one_user, "user") if users == 1 else (several_users, "users"),
              (buffer, "reset buffer"), (trail, "trails"), (cross, "reset")]
    for swatch, label in items:
        wide = min(users, len(USER_COLOURS)) if label == "users" else 3
        need = max(3, wide) * (2 * r + 2) + 3 + draw.textlength(label, font=font)
        if x + need > max_x:
            break
        x = _text(draw, swatch(x) + 3, y, label, font) + gap


@lru_cache(maxsize=8)
def _font(size_px: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    """DejaVu Sans (shipped with matplotlib: has ·, κ), else Pillow's default font."""
    try:
        import matplotlib

        return ImageFont.truetype(
            str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"), size_px)
    except (ImportError, OSError):
        return ImageFont.load_default(size_px)


# --- whole clips --------------------------------------------------------------------------------
def iter_frames(walk: Walk, indices: Iterable[int], *, size: tuple[int, int] = DEFAULT_SIZE,
                layout: Layout | None = None) -> Iterator[np.ndarray]:
    """Frames for trace rows ``indices`` (ascending); trails start at the first of them."""
    layout = layout or _walk_layout(walk, size)
    first = None
    for i in indices:
        first = i if first is None else first
        yield draw_frame(layout, frame_state(walk, i, trail_from=first))


def _walk_layout(walk: Walk, size: tuple[int, int]) -> Layout:
    return make_layout(walk.world, size, slices=walk.explain is not None, users=walk.users,
                       user=walk.user)


def real_time_fps(world: World, stride: int = 1) -> float:
    """Playback rate at which a clip of every ``stride``-th frame runs in real time.

    >>> from walker.world import World
    >>> from walker.types import EnvironmentSpec, frozen_array
    >>> room = EnvironmentSpec(boundary=frozen_array([[0, 0], [4, 0], [4, 4], [0, 4]]))
    >>> real_time_fps(World.from_specs(room, room), stride=2)  # timestep 0.05 s
    10.0
    """
    return 1.0 / (world.user.timestep_s * stride)


@dataclass(frozen=True, slots=True, kw_only=True)
class RenderInfo:
    """What :func:`render_walk` wrote."""

    path: Path
    frames: int
    width_px: int
    height_px: int
    fps: float
    first_frame: int
    last_frame: int
    trial_frames: int
    resets_shown: int
    first_time_s: float
    last_time_s: float
    """Simulated times of the first and last frame drawn."""
    bytes: int


def render_walk(walk: Walk, out: str | Path, *, start_frame: int = 0, frames: int | None = 300,
                stride: int = 2, fps: float | None = None,
                size: tuple[int, int] = DEFAULT_SIZE) -> RenderInfo:
    """Draw trace rows ``start_frame, start_frame + stride, …`` (``frames`` of them, or up to the
    end of the trial) of ``walk`` and write them to ``out`` (``.gif``, or ``.mp4`` with the
    ``video`` extra) at ``fps`` frames per second (default: real time, :func:`real_time_fps`).

    Raises
    ------
    ConfigError
        Bad size, frame range or output name (e.g. ``start_frame`` beyond the trial).
    DependencyNotInstalled
        ``.mp4`` without imageio's ffmpeg plugin.
    """
    from walker.pictures import gif

    out = gif.check_output(out)
    rows = frame_indices(walk.n_frames, start_frame=start_frame, frames=frames, stride=stride)
    fps = real_time_fps(walk.world, stride) if fps is None else fps
    gif.frame_duration_ms(fps)
    layout = _walk_layout(walk, size)
    palette = PALETTE if walk.users > 1 else _ONE_USER_PALETTE
    gif.write_animation(out, iter_frames(walk, rows, layout=layout), fps, palette=palette)
    started = walk.result.trace[rows.start:rows[-1] + 1, _COL["reset_started"]]
    return RenderInfo(path=out, frames=len(rows), width_px=layout.width_px,
                      height_px=layout.height_px, fps=float(fps), first_frame=rows.start,
                      last_frame=rows[-1], trial_frames=walk.n_frames,
                      resets_shown=int(np.count_nonzero(started)),
                      first_time_s=float(walk.result.trace[rows.start, _COL["t_s"]]),
                      last_time_s=float(walk.result.trace[rows[-1], _COL["t_s"]]),
                      bytes=out.stat().st_size)
