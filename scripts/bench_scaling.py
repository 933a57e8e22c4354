"""How visibility and ray casts scale with the size of the world: the sweep vs walker.geometry.visindex.

For generated worlds (walker.files.bigworlds: an office floor and a city block) of about 20, 200, 2,000,
10,000 and 20,000 static edges, prints the median over repeats of µs per query at random legal
observers (seeded), each kernel called from a compiled loop with reused scratch (for a machine
shared with other jobs: ``--stat min`` takes the fastest repeat instead, ``--rounds R`` measures
the table R times and keeps each cell's minimum):

* ``sweep``: walker.geometry.visibility.visibility_kernel_ws over every edge (the reference);
* ``index``: walker.geometry.visindex.index_visibility (triangular expansion + the sweep over candidates);
* ``ray`` / ``ray idx``: walker.geometry.ray_cast vs walker.geometry.visindex.index_ray_cast (random
  directions from the same observers);
* ``near`` / ``near idx``: walker.geometry.nearest_object vs walker.geometry.visindex.index_nearest_object.

and with ``--out PATH`` writes a log-log plot. ``walker bench --rows scaling`` measures the
visibility and ray-cast columns and Vis-Poly frames/s. Index build times are printed
too. Timing is never asserted in tests.

    python scripts/bench_scaling.py [--queries 2000] [--repeats 5] [--seed 1] [--stat median|min]
                                    [--rounds 1] [--edges 20 200 ...] [--out PATH]
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from walker.analysis.scaling import bench_queries
from walker.files.bigworlds import KINDS

EDGES = (20, 200, 2000, 10000, 20000)
STAT = {"median": statistics.median, "min": min}
TIMED = {"sweep": "sweep_us", "index": "index_us", "ray": "ray_us", "ray idx": "index_ray_us",
         "near": "near_us", "near idx": "index_near_us"}


def bench_world(kind: str, edges: int, queries: int, repeats: int, seed: int, stat) -> dict:
    """One row of the table: :func:`walker.analysis.scaling.bench_queries` with the nearest-edge
    columns, by the table's column names."""
    t = bench_queries(kind, edges, queries=queries, repeats=repeats, seed=seed, stat=stat,
                      nearest=True)
    row = {name: getattr(t, field) for name, field in TIMED.items()}
    row.update(edges=t.edges, triangles=t.triangles, build_s=t.build_s, vertices=t.ring_vertices)
    return row


def plot(rows: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5))
    styles = {"office": "o", "city": "s"}
    for kind, rs in rows.items():
        e = [r["edges"] for r in rs]
        m = styles[kind]
        ax.plot(e, [r["sweep"] for r in rs], m + "--", c="tab:red", label=f"sweep, {kind}")
        ax.plot(e, [r["index"] for r in rs], m + "-", c="tab:blue", label=f"visindex, {kind}")
        bx.plot(e, [r["ray"] for r in rs], m + "--", c="tab:red", label=f"ray_cast, {kind}")
        bx.plot(e, [r["ray idx"] for r in rs], m + "-", c="tab:blue",
                label=f"index_ray_cast, {kind}")
        bx.plot(e, [r["near"] for r in rs], m + ":", c="tab:orange",
                label=f"nearest_object, {kind}")
        bx.plot(e, [r["near idx"] for r in rs], m + "-.", c="tab:green",
                label=f"index_nearest_object, {kind}")
    ax.axhline(10.0, c="0.5", lw=0.8)
    ax.text(25, 11, "10 µs", color="0.4")
    for a, title in ((ax, "visibility polygon"), (bx, "ray cast and nearest edge")):
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel("static edges")
        a.set_ylabel("µs per query (one core, compiled)")
        a.set_title(title)
        a.grid(True, which="both", lw=0.3)
        a.legend(fontsize=7)
    fig.suptitle("walker: exact queries on generated worlds (bigworlds), old kernels vs visindex")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--edges", type=int, nargs="+", default=list(EDGES))
    ap.add_argument("--out", type=Path, default=None,
                    help="write a log-log plot of the table (walker bench --rows scaling --plot "
                         "draws media/visibility-scaling.png)")
    ap.add_argument("--rounds", type=int, default=1,
                    help="measure the whole table this many times and keep each cell's minimum")
    ap.add_argument("--stat", choices=tuple(STAT), default="median",
                    help="statistic over the repeats (min: on a machine shared with other jobs)")
    args = ap.parse_args()
    head = (f"{'world':<8}{'edges':>7}{'tris':>7}{'build s':>9}{'verts':>7}{'sweep µs':>11}"
            f"{'index µs':>10}{'speed-up':>9}{'ray µs':>9}{'ray idx':>9}{'near µs':>9}"
            f"{'near idx':>9}")
    print(head)
    rows: dict[str, list[dict]] = {}
    for rnd in range(args.rounds):  # rounds spread each world's runs over time (shared machines)
        for kind in KINDS:
            for i, edges in enumerate(args.edges):
                r = bench_world(kind, edges, args.queries, args.repeats, args.seed,
                                STAT[args.stat])
                if rnd == 0:
                    rows.setdefault(kind, []).append(r)
                else:
                    best = rows[kind][i]
                    for name in TIMED:
                        best[name] = min(best[name], r[name])
    for kind, rs in rows.items():
        for r in rs:
            print(f"{kind:<8}{r['edges']:>7}{r['triangles']:>7}{r['build_s']:>9.2f}"
                  f"{r['vertices']:>7.0f}{r['sweep']:>11.1f}{r['index']:>10.2f}"
                  f"{r['sweep'] / r['index']:>8.1f}x{r['ray']:>9.2f}{r['ray idx']:>9.2f}"
                  f"{r['near']:>9.2f}{r['near idx']:>9.2f}", flush=True)
    if args.out is not None:
        plot(rows, args.out)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
