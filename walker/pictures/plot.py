"""Static pictures with matplotlib: one whole walk (both trails, the resets) and a world preview.

Figures are built as :class:`matplotlib.figure.Figure` objects and saved with the Agg canvas;
``pyplot`` is never imported, so no global figure state or window is involved and nothing changes
matplotlib's settings for the caller. Both panels of a figure use one scale (their widths follow
the environments' widths), and the colours follow the paper's figures and
:data:`walker.pictures.render.COLOURS`: black obstacles on white walkable space, physical blue,
virtual red.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from walker.errors import ConfigError
from walker.pictures.render import COLOURS, Walk, user_colours
from walker.simulation.frame import TRACE_COLUMNS
from walker.world import Environment, World, regular_polygon

__all__ = ["FORMATS", "check_output", "world_figure", "walk_figure", "plot_world", "plot_walk"]

FORMATS = (".png", ".svg", ".pdf")
"""File suffixes the plots can be written as."""

_COL = {c: i for i, c in enumerate(TRACE_COLUMNS)}
_PANEL_HEIGHT_IN = 4.5  # inches of the taller environment
_MARGIN_M = 0.4
_MOVING_SAMPLES = 6  # faded positions drawn per moving obstacle on a walk plot


def _rgb(name: str) -> tuple[float, float, float]:
    return tuple(v / 255 for v in COLOURS[name])


def check_output(path: str | Path) -> Path:
    """Check that ``path`` names a format matplotlib writes here (before any work is done)."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise ConfigError(f"cannot write {str(path)!r}: expected a file name ending in "
                          f"{', '.join(FORMATS)}, got {path.suffix or 'no suffix'!r}")
    return path


# --- figures ------------------------------------------------------------------------------------
def _panels(world: World, title: str) -> tuple[Figure, tuple]:
    """A figure with the physical and the virtual panel at one scale."""
    envs = (world.physical, world.virtual)
    spans = [(e.bounds[2] - e.bounds[0] + 2 * _MARGIN_M, e.bounds[3] - e.bounds[1] + 2 * _MARGIN_M)
             for e in envs]
    tall = max(h for _, h in spans)
    in_per_m = _PANEL_HEIGHT_IN / tall
    width_in = sum(w for w, _ in spans) * in_per_m + 1.6
    fig = Figure(figsize=(width_in, _PANEL_HEIGHT_IN + 1.3), layout="constrained")
    fig.get_layout_engine().set(h_pad=0.06)
    axes = fig.subplots(1, 2, width_ratios=[w for w, _ in spans])
    for ax, env, name in zip(axes, envs, ("physical", "virtual"), strict=True):
        x0, y0, x1, y1 = env.bounds
        cy = (y0 + y1) / 2
        ax.set_xlim(x0 - _MARGIN_M, x1 + _MARGIN_M)
        ax.set_ylim(cy - tall / 2, cy + tall / 2)  # same height in metres: same scale
        ax.set_aspect("equal", adjustable="box")
        ax.set_facecolor(_rgb("outside"))
        ax.set_title(f"{name} ({x1 - x0:g} × {y1 - y0:g} m)", fontsize=10)
        ax.tick_params(labelsize=8)
        ax.set_xlabel("x (m)", fontsize=8)
        _draw_environment(ax, env)
    axes[0].set_ylabel("y (m)", fontsize=8)
    wrap = max(40, int(width_in * 11))  # characters per line at 10 pt
    fig.suptitle("\n".join(line for part in title.split("\n") for line in textwrap.wrap(part, wrap)),
                 fontsize=10)
    return fig, tuple(axes)


def _shared_legend(fig: Figure, axes, ncol: int | None = None) -> None:
    """One legend under both panels (each label once), so no panel content is covered; in
    ``ncol`` columns (default: one row)."""
    seen: dict[str, object] = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(label, handle)
    labels = sorted(seen, key=lambda k: not k.endswith(" path"))  # the two paths first
    if labels:
        fig.legend([seen[k] for k in labels], labels, loc="outside lower center",
                   ncol=len(seen) if ncol is None else min(ncol, len(seen)),
                   fontsize=8, frameon=False)


def _draw_environment(ax, env: Environment) -> None:
    ax.add_patch(Polygon(env.boundary, closed=True, facecolor="white", edgecolor=_rgb("wall"),
                         linewidth=1.6, zorder=1))
    for ring in env.obstacles:
        ax.add_patch(Polygon(ring, closed=True, facecolor=_rgb("wall"), edgecolor=_rgb("wall"),
                             linewidth=0.8, zorder=2))


def _moving_ring(ax, m, centre, *, alpha: float, label=None) -> None:
    ring = regular_polygon(float(centre[0]), float(centre[1]), m.radius_m, m.sides)
    ax.add_patch(Polygon(ring, closed=True, facecolor=_rgb("moving"),
                         edgecolor=_rgb("moving_edge"), linewidth=0.6, alpha=alpha, zorder=3,
                         label=label))


def world_figure(world: World) -> Figure:
    """Both environments of ``world``: walls, obstacles, moving obstacles (their tracks) and the
    physical room's centre (docs/model.md#center)."""
    u = world.user
    title = (world.label if not world.description else f"{world.label}: {world.description}") + (
        f"\nuser: radius {u.radius_m:g} m, reset buffer {u.reset_buffer_m:g} m, "
        f"{u.walk_speed_mps:g} m/s, timestep {u.timestep_s:g} s; path model {world.path.model!r}")
    fig, axes = _panels(world, title)
    for ax, env in zip(axes, (world.physical, world.virtual), strict=True):
        orca = 0
        for k, m in enumerate(env.moving_obstacles):
            if m.trajectory is None:
                orca += 1
                continue
            track = np.asarray(m.trajectory)
            ax.plot(track[:, 0], track[:, 1], color=_rgb("moving_edge"), linewidth=0.8,
                    linestyle=":", zorder=3, label="moving obstacle track" if k == 0 else None)
            _moving_ring(ax, m, track[0], alpha=0.9,
                         label="moving obstacle (start)" if k == 0 else None)
        if env is world.physical:
            cx, cy = env.center
            ax.plot([cx], [cy], marker="+", markersize=11, markeredgewidth=1.8,
                     color=_rgb("wall"), linestyle="none", zorder=4,
                     label=f"room centre ({cx:g}, {cy:g})")
        if orca:
            ax.text(0.02, 0.02, f"{orca} moving obstacle{'s' if orca > 1 else ''} on ORCA paths "
                    "(placed per trial)", transform=ax.transAxes, fontsize=8, zorder=5,
                    bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8})
    _shared_legend(fig, axes)
    return fig


def walk_figure(walk: Walk) -> Figure:
    """One whole traced walk: physical and virtual trails, reset points, start and end.

    With several users (docs/model.md#users) the physical panel has every user's trail in their
    colour (:func:`walker.pictures.render.user_colours`), the virtual panel the shown user's.
    """
    r = walk.result
    trace = r.trace
    if trace is None or len(trace) == 0:
        raise ValueError("the walk has no trace (record it with walker.pictures.render.record_walk)")
    several = walk.users > 1
    who = f" · user {r.user} of {r.users}" if several else ""
    title = (f"{r.world} · {r.controller} (reset {r.reset_policy}) · path {r.path}{who} · "
             f"seed {r.seed}: {r.resets} resets, {r.virtual_distance_m:.1f} m virtual, "
             f"{r.physical_distance_m:.1f} m physical, {r.sim_time_s:.0f} s"
             + ("" if r.status == "ok" else f" [{r.status}]"))
    if several:
        title += "\nin the room: " + ", ".join(
            f"user {o.user} {o.resets} resets" + ("" if o.status == "ok" else f" [{o.status}]")
            for o in walk.results if o is not r)
    fig, axes = _panels(walk.world, title)
    moving = r.moving_trace or {}
    for ax, space, env in zip(axes, ("physical", "virtual"),
                              (walk.world.physical, walk.world.virtual), strict=True):
        if not several:
            _trail(ax, trace, space, _rgb(f"{space}_edge"), f"{space} path",
                   f"reset ({int(np.count_nonzero(trace[:, _COL['reset_started']]))})",
                   _rgb("user"), moving=(env, moving.get(space)))
            continue
        if space in moving:
            _moving_history(ax, env, moving[space])
        shown = walk.results if space == "physical" else (r,)
        for o in shown:
            fill, line = (tuple(v / 255 for v in c) for c in user_colours(o.user))
            colour = line if space == "physical" else _rgb(f"{space}_edge")
            _trail(ax, o.trace, space, colour, f"user {o.user} {space} path", "reset", fill)
    _shared_legend(fig, axes, ncol=None if not several else 5)
    return fig


def _trail(ax, trace: np.ndarray, space: str, colour, label: str, reset_label: str,
           start_fill, *, moving=(None, None)) -> None:
    """One user's trail in one panel: the path, a × per reset, the start and the end; the
    moving obstacles ``(env, centres)`` are drawn under the path (zorder), listed after it in
    the legend."""
    if trace is None or len(trace) == 0:
        return
    x = trace[:, _COL[f"{space[:4]}_x"]]
    y = trace[:, _COL[f"{space[:4]}_y"]]
    started = trace[:, _COL["reset_started"]] > 0
    ax.plot(x, y, color=colour, linewidth=0.6, alpha=0.85, zorder=4, label=label)
    if moving[1] is not None:
        _moving_history(ax, *moving)
    ax.plot(x[started], y[started], linestyle="none", marker="x", markersize=5,
            markeredgewidth=1.2, color=_rgb("reset_mark"), zorder=6, label=reset_label)
    ax.plot([x[0]], [y[0]], linestyle="none", marker="o", markersize=8,
            markerfacecolor=start_fill, markeredgecolor="black", zorder=7, label="start")
    ax.plot([x[-1]], [y[-1]], linestyle="none", marker="s", markersize=7,
            markerfacecolor="white", markeredgecolor="black", zorder=7, label="end")


def _moving_history(ax, env: Environment, centres: np.ndarray) -> None:
    """Tracks of the moving obstacles, with faded rings at a few times (paper Fig. 5 style).
    Other users' bodies are left out (their trails are drawn as users)."""
    samples = np.linspace(0, len(centres) - 1, _MOVING_SAMPLES).round().astype(int)
    for k, m in enumerate(env.moving_obstacles):
        if m.motion == "user":
            continue
        c = centres[:, k]
        ax.plot(c[:, 0], c[:, 1], color=_rgb("moving"), linewidth=0.5, alpha=0.6, zorder=3,
                label="moving obstacles" if k == 0 else None)
        for j, i in enumerate(samples):
            _moving_ring(ax, m, c[i], alpha=0.15 + 0.6 * j / max(len(samples) - 1, 1))


# --- files --------------------------------------------------------------------------------------
def _save(fig: Figure, out: str | Path, dpi: int) -> Path:
    from walker.files.atomic import atomic_write

    out = check_output(out)
    atomic_write(out, lambda tmp: fig.savefig(
        tmp, dpi=dpi, format=out.suffix.lower().lstrip("."), facecolor="white"))
    return out


def plot_world(world: World, out: str | Path, *, dpi: int = 150) -> Path:
    """Write :func:`world_figure` of ``world`` to ``out`` (.png, .svg or .pdf); returns the path."""
    return _save(world_figure(world), out, dpi)


def plot_walk(walk: Walk, out: str | Path, *, dpi: int = 150) -> Path:
    """Write :func:`walk_figure` of ``walk`` to ``out`` (.png, .svg or .pdf); returns the path."""
    return _save(walk_figure(walk), out, dpi)
