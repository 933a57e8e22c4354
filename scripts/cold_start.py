"""Time a cold start of the README's job: `walker run` with an empty numba cache, then warm.

    python scripts/cold_start.py [--paths 3] [--keep]

Each run gets a new empty NUMBA_CACHE_DIR (/tmp/cold-start-*), so nothing is loaded from the
kernels cached beside the sources; the script checks that numba wrote its cache there. It prints
the load (uptime) beside every figure, the compiling line walker printed, and each trial's
wall_time_s (which excludes compilation: docs/model.md#compilation).
"""

from __future__ import annotations

import argparse
import csv
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _load() -> str:
    return os.getloadavg().__repr__()


def _run(cache: Path, out: Path, paths: int) -> tuple[float, str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    cmd = [sys.executable, "-m", "walker", "run", "worlds/exp1.yaml", "--controller", "vispoly",
           "--paths", str(paths), "--seed", "1", "--out", str(out)]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    took = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"walker run failed ({p.returncode}):\n{p.stderr}")
    line = next((x.strip() for x in p.stderr.replace("\r", "\n").splitlines()
                 if "compiling" in x), "(no compiling line)")
    return took, line


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paths", type=int, default=3)
    ap.add_argument("--keep", action="store_true", help="keep the cache and output folders")
    a = ap.parse_args()
    cache = Path(tempfile.mkdtemp(prefix="cold-start-"))
    work = Path(tempfile.mkdtemp(prefix="cold-start-out-"))
    try:
        for name in ("cold", "warm"):
            out = work / name
            load = _load()
            took, line = _run(cache, out, a.paths)
            walls = [float(r["wall_time_s"]) for r in csv.DictReader(open(out / "trials.csv"))]
            print(f"{name}: {took:.1f} s (load before {load}, after {_load()}); "
                  f"wall_time_s {', '.join(f'{w:.2f}' for w in walls)}; {line}")
        n = sum(1 for _ in cache.rglob("*.nbi"))
        print(f"numba cache: {n} index files written to {cache}")
        if not n:
            print("warning: numba wrote no cache there (NUMBA_CACHE_DIR ignored?)")
    finally:
        if not a.keep:
            shutil.rmtree(cache, ignore_errors=True)
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
