"""Experiment 1 on the authors' own paths: walker next to the authors' simulator.

Runs ARC and Vis-Poly with R2FD on ``worlds/exp1.yaml`` with the authors' random stream
(``--rng c_rand``, seed 3226288), with walker's float64 and with the authors' float32 arithmetic,
ARC also with the authors' memory across paths, and prints Markdown tables: per path the virtual
length, frames and resets, and the totals next to the authors' (docs/model.md#authors-exp1).

With ``--ties`` it also counts, in the float64 runs, the decisions that are near-ties: resets
whose two best R2FD directions have losses within ``--tol`` m, and frames whose two best Vis-Poly
physical slices are within ``--tol`` m² of the active virtual slice's area. ``--partings`` says
where each float64 walk parts from the authors' arithmetic's and whether a near-tie was decided
just before.

    python scripts/authors_exp1.py [--paths 10] [--ties | --partings]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from walker.controllers import make_controller  # noqa: E402
from walker.defaults import AUTHORS_SEED, R2FD_DIRECTIONS, R2FD_FACING_EPS  # noqa: E402
from walker.files.worldfile import load_world  # noqa: E402
from walker.geometry import facing_normal, nearest_object, ray_cast  # noqa: E402
from walker.geometry.visibility import slices, visibility_polygon  # noqa: E402
from walker.resets import make_reset_policy  # noqa: E402
from walker.simulation.sim import BatchSimulation, SimOptions  # noqa: E402

AUTHORS = {"arc": (212_970, 1474), "vispoly": (194_664, 1248)}
"""The authors' simulator on these 10 paths (pasumi@8273d1e, Linux, g++ 12 -O3, float abs):
total frames (one idle frame per path included) and resets."""

RUNS = (
    ("arc", "float64", "trial"),
    ("arc", "authors", "trial"),
    ("arc", "authors", "run"),
    ("vispoly", "float64", "trial"),
    ("vispoly", "authors", "trial"),
)


def run(world, controller: str, arithmetic: str, memory: str, paths: int, trace: bool = False):
    params = {"memory": memory} if controller == "arc" else {}
    sim = BatchSimulation(world, make_controller(controller, **params), make_reset_policy("r2fd"),
                          seed=AUTHORS_SEED, n_slots=min(paths, 16),
                          options=SimOptions(rng="c_rand", arithmetic=arithmetic, trace=trace))
    return sorted(sim.run(range(paths)), key=lambda r: r.path)


def label(controller, arithmetic, memory):
    name = {"arc": "ARC", "vispoly": "Vis-Poly"}[controller]
    return f"{name} {arithmetic}" + (", memory: run" if memory == "run" else "")


def tables(world, paths: int) -> dict:
    results = {}
    for c, a, m in RUNS:
        t0 = time.perf_counter()
        results[(c, a, m)] = run(world, c, a, m, paths)
        print(f"<!-- {label(c, a, m)}: {time.perf_counter() - t0:.1f} s -->", file=sys.stderr)
    for controller in ("arc", "vispoly"):
        keys = [k for k in RUNS if k[0] == controller]
        head = ["path", "virtual m (float64)", "virtual m (authors)"]
        for k in keys:
            head += [f"{label(*k)} frames", "resets"]
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        f64 = results[keys[0]]
        a32 = results[next(k for k in keys if k[1] == "authors")]
        for i in range(paths):
            row = [str(i), f"{f64[i].virtual_distance_m:.2f}", f"{a32[i].virtual_distance_m:.2f}"]
            for k in keys:
                r = results[k][i]
                row += [f"{r.frames:,}", str(r.resets)]
            print("| " + " | ".join(row) + " |")
        row = ["total", f"{sum(r.virtual_distance_m for r in f64):.1f}",
               f"{sum(r.virtual_distance_m for r in a32):.1f}"]
        for k in keys:
            rs = results[k]
            row += [f"{sum(r.frames for r in rs):,} (+{paths} = {sum(r.frames for r in rs) + paths:,})",
                    f"**{sum(r.resets for r in rs)}**"]
        print("| " + " | ".join(row) + " |")
        if paths == 10:
            frames, resets = AUTHORS[controller]
            print(f"\nThe authors' simulator: {frames:,} frames (one idle frame per path "
                  f"included), **{resets}** resets.\n")
        else:
            print()
    return results


def r2fd_losses(obs_phys, virt, world):
    """Loss per eligible R2FD direction (walker's float64 kernel, recomputed)."""
    p, v = world.physical, world.virtual
    _, s, _ = nearest_object(obs_phys[0], obs_phys[1], p.segs, p.seg_obj, p.n_segs)
    seg = p.segs[s]
    nx, ny = facing_normal(obs_phys[0], obs_phys[1], *seg, world.rules.corner_normal)
    dv = ray_cast(virt[0], virt[1], math.cos(virt[2]), math.sin(virt[2]), v.segs, v.n_segs)
    out = []
    for k in range(R2FD_DIRECTIONS):
        a = 2.0 * math.pi * k / R2FD_DIRECTIONS
        dx, dy = math.cos(a), math.sin(a)
        if dx * nx + dy * ny < R2FD_FACING_EPS:
            continue
        out.append(abs(ray_cast(obs_phys[0], obs_phys[1], dx, dy, p.segs, p.n_segs) - dv))
    return sorted(out)


def best_two_slices(world, phys, virt):
    """The two smallest |A_V − A| over the eligible physical slices (Vis-Poly's defaults)."""
    pv = slices(visibility_polygon(world.physical, phys[:2]), phys[:2], phys[2])
    vv = slices(visibility_polygon(world.virtual, virt[:2]), virt[:2], virt[2])
    if len(pv) < 2 or len(vv) == 0:
        return None
    eligible = pv.offset_rad <= 0.5 * math.pi
    if not eligible.any():
        eligible[:] = True
    d = np.sort(np.abs(pv.area_m2[eligible] - vv.area_m2[0]))
    return d[:2] if len(d) >= 2 else None


def ties(world, paths: int, tol: float) -> None:
    arc = run(world, "arc", "float64", "trial", paths, trace=True)
    near = total = 0
    for r in arc:
        for row in r.trace[r.trace[:, 12] > 0]:
            losses = r2fd_losses(row[2:5], row[5:8], world)
            total += 1
            near += len(losses) > 1 and losses[1] - losses[0] < tol
    print(f"- ARC float64: {near} of {total} resets ({100 * near / total:.1f} %) have two R2FD "
          f"directions within {tol:g} m of the best loss.")
    vp = run(world, "vispoly", "float64", "trial", paths, trace=True)
    near = frames = 0
    for r in vp:
        normal = r.trace[r.trace[:, 8] != 2]
        for row in normal:
            two = best_two_slices(world, row[2:5], row[5:8])
            frames += 1
            near += two is not None and two[1] - two[0] < tol
    print(f"- Vis-Poly float64: {near} of {frames} redirected frames ({100 * near / frames:.2f} %) "
          f"have two eligible physical slices within {tol:g} m² of the best area match.")


def partings(world, paths: int, tol: float) -> None:
    """Where each float64 walk parts from the authors' arithmetic's (more than 1 mm apart), and
    whether the decision just before was a near-tie."""
    for controller in ("arc", "vispoly"):
        a = run(world, controller, "float64", "trial", paths, trace=True)
        b = run(world, controller, "authors", "trial", paths, trace=True)
        kinds = {"R2FD near-tie": 0, "slice near-tie": 0, "other": 0, "never": 0}
        for ra, rb in zip(a, b, strict=True):
            n = min(len(ra.trace), len(rb.trace))
            d = np.hypot(ra.trace[:n, 2] - rb.trace[:n, 2], ra.trace[:n, 3] - rb.trace[:n, 3])
            far = np.flatnonzero(d > 1e-3)
            if not len(far):
                kinds["never"] += 1
                continue
            f = int(far[0])
            # the last decision before the parting: a reset start (R2FD) or a redirected frame
            starts = np.flatnonzero(rb.trace[:f + 1, 12] > 0)
            kind = "other"
            if len(starts) and f - starts[-1] <= 82:  # within that reset's turn
                row = rb.trace[starts[-1]]
                losses = r2fd_losses(row[2:5], row[5:8], world)
                if len(losses) > 1 and losses[1] - losses[0] < tol:
                    kind = "R2FD near-tie"
            if kind == "other" and controller == "vispoly":
                for g in range(f, max(f - 5, 0), -1):
                    two = best_two_slices(world, rb.trace[g - 1, 2:5], rb.trace[g - 1, 5:8])
                    if two is not None and two[1] - two[0] < tol:
                        kind = "slice near-tie"
                        break
            kinds[kind] += 1
            print(f"  {controller} path {ra.path}: parts at frame {f} ({kind}); resets "
                  f"{ra.resets} (float64) vs {rb.resets} (authors)")
        print(f"- {controller}: " + ", ".join(f"{k} {v}" for k, v in kinds.items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paths", type=int, default=10)
    ap.add_argument("--ties", action="store_true", help="count the near-ties of the float64 runs")
    ap.add_argument("--partings", action="store_true",
                    help="where each float64 walk parts from the authors' arithmetic's, and why")
    ap.add_argument("--tol", type=float, default=1e-5)
    args = ap.parse_args()
    world = load_world(ROOT / "worlds" / "exp1.yaml")
    if args.partings:
        partings(world, args.paths, args.tol)
        return
    tables(world, args.paths)
    if args.ties:
        ties(world, args.paths, args.tol)


if __name__ == "__main__":
    main()
