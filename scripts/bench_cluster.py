"""Trials per second on a real Dask cluster against the number of worker processes.

Starts ``dask scheduler`` and ``dask worker --nworkers N --nthreads 1`` as separate processes
(``walker.simulation.cluster.local_cluster``: bound to 127.0.0.1 only), each in a temporary folder
of its own (so the workers share no working folder with this process and
can only run what the tasks carry: docs/model.md#clusters), runs one study through
``run_study(..., scheduler=ADDRESS)`` and checks that its trials equal a serial run's.

    python scripts/bench_cluster.py --world worlds/exp1.yaml --controller vispoly --paths 16
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from walker.simulation.cluster import local_cluster
from walker.simulation.experiment import ControllerSpec, Study, run_study

WALL_CLOCK = {"wall_time_s"}


def run(world: str, controller: str, paths: int, slots: int, workers: int, seed: int,
        out: Path) -> tuple[float, list[dict]]:
    """Trials/s of one study on a fresh cluster of ``workers`` single-threaded processes."""
    study = Study(worlds=(world,), controllers=(ControllerSpec(name=controller),), paths=paths,
                  seed=seed)
    with tempfile.TemporaryDirectory() as tmp, local_cluster(tmp, workers) as cluster:
        # warm-up: every worker compiles the kernels once (numba's cache is per folder)
        run_study(Study(worlds=(world,), controllers=study.controllers, paths=workers,
                        seed=seed + 1), out / f"warm-{workers}", scheduler=cluster.address,
                  slots=1)
        t0 = time.perf_counter()
        rows = run_study(study, out / f"workers-{workers}", scheduler=cluster.address,
                         slots=slots)
        elapsed = time.perf_counter() - t0
    return len(rows) / elapsed, rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="worlds/exp1.yaml")
    ap.add_argument("--controller", default="vispoly")
    ap.add_argument("--paths", type=int, default=16)
    ap.add_argument("--slots", type=int, default=2, help="paths per task (default: 2)")
    ap.add_argument("--workers", default="1,2,4", help="worker-process counts (default: 1,2,4)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        study = Study(worlds=(args.world,), controllers=(ControllerSpec(name=args.controller),),
                      paths=args.paths, seed=args.seed)
        serial = run_study(study, out / "serial", workers=1, slots=args.slots)
        ref = [{k: v for k, v in r.items() if k not in WALL_CLOCK} for r in serial]
        print(f"{args.world} {args.controller}, {args.paths} paths, {args.slots} per task")
        print("| worker processes | trials/s | equals serial |")
        print("|---:|---:|---|")
        for n in (int(v) for v in args.workers.split(",")):
            rate, rows = run(args.world, args.controller, args.paths, args.slots, n, args.seed, out)
            same = [{k: v for k, v in r.items() if k not in WALL_CLOCK} for r in rows] == ref
            print(f"| {n} | {rate:.2f} | {'yes' if same else 'NO'} |", flush=True)


if __name__ == "__main__":
    main()
