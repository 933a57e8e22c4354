"""Trials per second on a real Dask cluster against the number of worker processes.

Starts ``dask scheduler`` and ``dask worker --nworkers N --nthreads 1`` as separate processes, each
in a temporary folder of its own (so the workers share no working folder with this process and
can only run what the tasks carry: docs/model.md#clusters), runs one study through
``run_study(..., scheduler=ADDRESS)`` and checks that its trials equal a serial run's.

    python scripts/bench_cluster.py --world worlds/exp1.yaml --controller vispoly --paths 16
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from walker.simulation.experiment import ControllerSpec, Study, run_study

WALL_CLOCK = {"wall_time_s"}


def _wait_for_address(path: Path, timeout_s: float = 60.0) -> str:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            return json.loads(path.read_text())["address"]
        except (OSError, ValueError, KeyError):
            time.sleep(0.2)
    raise SystemExit("the dask scheduler did not start")


def _wait_for_workers(address: str, n: int, timeout_s: float = 120.0) -> None:
    from dask.distributed import Client

    with Client(address) as client:
        client.wait_for_workers(n, timeout=timeout_s)


def run(world: str, controller: str, paths: int, slots: int, workers: int, seed: int,
        out: Path) -> tuple[float, list[dict]]:
    """Trials/s of one study on a fresh cluster of ``workers`` single-threaded processes."""
    dask = str(Path(sys.executable).with_name("dask"))
    study = Study(worlds=(world,), controllers=(ControllerSpec(name=controller),), paths=paths,
                  seed=seed)
    with tempfile.TemporaryDirectory() as tmp:
        sched, work = Path(tmp, "scheduler"), Path(tmp, "worker")
        sched.mkdir()
        work.mkdir()
        sfile = sched / "scheduler.json"
        procs = [subprocess.Popen([dask, "scheduler", "--port", "0", "--no-dashboard",
                                   "--scheduler-file", str(sfile)], cwd=sched,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
        try:
            address = _wait_for_address(sfile)
            procs.append(subprocess.Popen(
                [dask, "worker", address, "--nworkers", str(workers), "--nthreads", "1",
                 "--no-dashboard", "--local-directory", str(work)], cwd=work,
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
            _wait_for_workers(address, workers)
            # warm-up: every worker compiles the kernels once (numba's cache is per folder)
            run_study(Study(worlds=(world,), controllers=study.controllers, paths=workers,
                            seed=seed + 1), out / f"warm-{workers}", scheduler=address, slots=1)
            t0 = time.perf_counter()
            rows = run_study(study, out / f"workers-{workers}", scheduler=address, slots=slots)
            elapsed = time.perf_counter() - t0
        finally:
            for p in procs[::-1]:
                p.terminate()
            for p in procs[::-1]:
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    p.kill()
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
