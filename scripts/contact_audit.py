"""Contact audit: the frames in which the user's body certainly overlaps geometry, against the
frames walker counts.

For each path, walks the trial twice: traced (frame by frame, every pose and every moving
obstacle's centre recorded) and as a run does it (the fused loop where it applies). An
independent oracle, shapely, measures every traced frame's end: the body (a circle of
``user.radius_m`` about the centre) certainly overlaps a solid when the centre's distance to it is
below the radius by more than 1 µm (0 inside it), and certainly not when above by more. The table
gives, per space, the frames the oracle finds certainly in contact next to walker's counts
(``collision_frames``, ``virtual_contact_frames``) of the traced and of the fused run.

    python scripts/contact_audit.py worlds/cart.yaml --controller arc --paths 3
    python scripts/contact_audit.py worlds/bus.yaml --controller vispoly --paths 1
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import shapely

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import walker  # noqa: E402
from walker.world import regular_polygon  # noqa: E402

MARGIN_M = 1e-6


def _certain(env, centres_xy: np.ndarray, moving: np.ndarray | None, radius: float) -> tuple:
    """(frames certainly in contact, frames uncertain) of a traced walk in one environment."""
    solid = shapely.box(*np.add(env.bounds, (-1e4, -1e4, 1e4, 1e4))).difference(env.free_space)
    shapely.prepare(solid)
    sure = unsure = 0
    for f, (x, y) in enumerate(centres_xy):
        p = shapely.Point(x, y)
        d = solid.distance(p)
        if moving is not None:
            for k, m in enumerate(env.moving_obstacles):
                cx, cy = moving[f, k]
                poly = shapely.Polygon(regular_polygon(cx, cy, m.radius_m, m.sides))
                d = min(d, poly.distance(p))
        if d < radius - MARGIN_M:
            sure += 1
        elif d <= radius + MARGIN_M:
            unsure += 1
    return sure, unsure


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("world")
    ap.add_argument("--controller", default="arc")
    ap.add_argument("--paths", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    world = walker.load_world(args.world)
    r_m = world.user.radius_m
    traced = walker.simulate(world, args.controller, paths=args.paths, seed=args.seed, trace=True)
    fused = walker.simulate(world, args.controller, paths=args.paths, seed=args.seed)
    cols = ("path", "physical: certain", "counted (traced)", "counted (run)",
            "virtual: certain", "counted (traced)", "counted (run)")
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    from walker.simulation.frame import TRACE_COLUMNS

    ix, iy = TRACE_COLUMNS.index("phys_x"), TRACE_COLUMNS.index("phys_y")
    jx, jy = TRACE_COLUMNS.index("virt_x"), TRACE_COLUMNS.index("virt_y")
    for t, r in zip(traced, fused, strict=True):
        mt = t.moving_trace or {}
        p_sure, p_unsure = _certain(world.physical, t.trace[:, [ix, iy]], mt.get("physical"), r_m)
        v_sure, v_unsure = _certain(world.virtual, t.trace[:, [jx, jy]], mt.get("virtual"), r_m)
        note = lambda u: f" (+{u} within 1 µm)" if u else ""  # noqa: E731
        print(f"| {t.path} | {p_sure}{note(p_unsure)} | {t.collision_frames} | "
              f"{r.collision_frames} | {v_sure}{note(v_unsure)} | {t.virtual_contact_frames} | "
              f"{r.virtual_contact_frames} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
