"""A Dask cluster on this machine for trying and measuring ``--scheduler``: a scheduler and
worker processes started as the ``dask`` command starts them, each in a folder of its own, bound to
loopback, optionally with TLS (docs/model.md#clusters).

A Dask scheduler runs whatever any client that reaches it submits, and a ``tcp://`` one asks no
credentials: whoever can connect to it can run code as the user who started it. So everything here
listens on ``127.0.0.1`` only (the scheduler, the workers, their nannies and the HTTP servers that
serve dashboards and metrics, which ``--no-dashboard`` does not switch off), and with
:class:`ClusterTLS` every connection is mutual TLS: only holders of a certificate signed by the
given authority connect.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from walker.errors import ConfigError, DependencyNotInstalled

__all__ = ["ClusterTLS", "LocalCluster", "local_cluster", "LOOPBACK"]

LOOPBACK = "127.0.0.1"


@dataclass(frozen=True, slots=True)
class ClusterTLS:
    """The PEM files of mutual TLS: the certificate authority that signed every party's
    certificate, and this party's certificate and private key."""

    ca_file: str
    cert: str
    key: str

    def check(self) -> None:
        """A ConfigError naming the first file that cannot be read."""
        for flag, path in (("--tls-ca-file", self.ca_file), ("--tls-cert", self.cert),
                           ("--tls-key", self.key)):
            try:
                with open(path, "rb") as fh:
                    fh.read(1)
            except OSError as e:
                raise ConfigError(f"{flag} {path}: cannot read it: {e.strerror or e}") from None

    def security(self):
        """Dask's ``Security`` for a client: encryption required, these files."""
        try:
            from distributed.security import Security
        except ImportError:
            raise DependencyNotInstalled("TLS needs Dask: pip install 'walker[dask]'") from None
        self.check()
        return Security(tls_ca_file=self.ca_file, tls_client_cert=self.cert,
                        tls_client_key=self.key, require_encryption=True)

    def cli_args(self) -> list[str]:
        """The same files as options of ``dask scheduler`` and ``dask worker``."""
        return ["--tls-ca-file", self.ca_file, "--tls-cert", self.cert, "--tls-key", self.key]


@dataclass(frozen=True, slots=True)
class LocalCluster:
    """A running :func:`local_cluster`: the scheduler's address and the processes, the
    scheduler first."""

    address: str
    processes: tuple[subprocess.Popen, ...]


def _dask_command() -> str:
    dask = Path(sys.executable).with_name("dask")
    if not dask.exists():
        raise DependencyNotInstalled("the dask command is not installed beside this Python: "
                                     "pip install 'walker[dask]'")
    return str(dask)


def _address(scheduler_file: Path, proc: subprocess.Popen, timeout_s: float) -> str:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            return json.loads(scheduler_file.read_text())["address"]
        except (OSError, ValueError, KeyError):
            pass
        if proc.poll() is not None:
            raise ConfigError(f"the dask scheduler exited at start (status {proc.returncode})")
        time.sleep(0.2)
    raise ConfigError(f"the dask scheduler did not start within {timeout_s:g} s")


@contextmanager
def local_cluster(folder: str | os.PathLike, workers: int, *, tls: ClusterTLS | None = None,
                  timeout_s: float = 120.0) -> Iterator[LocalCluster]:
    """Start ``dask scheduler`` and ``dask worker --nworkers WORKERS --nthreads 1`` in
    ``folder/scheduler`` and ``folder/worker`` (no working folder shared with this process),
    bound to loopback; wait until every worker has joined; stop them all on exit."""
    dask = _dask_command()
    root = Path(folder)
    sched, work = root / "scheduler", root / "worker"
    sched.mkdir(parents=True, exist_ok=True)
    work.mkdir(parents=True, exist_ok=True)
    sfile = sched / "scheduler.json"
    sfile.unlink(missing_ok=True)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # only what is installed
    extra = tls.cli_args() if tls else []
    loopback = ["--host", LOOPBACK, "--dashboard-address", f"{LOOPBACK}:0"]
    procs = [subprocess.Popen(
        [dask, "scheduler", *loopback, "--port", "0", *(["--protocol", "tls"] if tls else []),
         *extra, "--scheduler-file", str(sfile)],
        cwd=sched, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        address = _address(sfile, procs[0], timeout_s)
        procs.append(subprocess.Popen(
            [dask, "worker", address, *loopback, "--nworkers", str(workers), "--nthreads", "1",
             *extra, "--local-directory", str(work)],
            cwd=work, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from dask.distributed import Client

        with Client(address, security=tls.security() if tls else None,
                    timeout=timeout_s) as client:
            client.wait_for_workers(workers, timeout=timeout_s)
        yield LocalCluster(address, tuple(procs))
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
