"""Tasks carry the world itself (docs/model.md#clusters): bundles of the world file and every file
it names, checked by hash, and a real Dask scheduler and worker started in folders of their own."""

from __future__ import annotations

import hashlib
import ipaddress
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from walker.errors import WorldError
from walker.files.bundle import WorldBundle, bundle_world, load_bundle
from walker.files.worldfile import load_world, world_files
from walker.simulation.cluster import ClusterTLS, local_cluster
from walker.simulation.experiment import ControllerSpec, Study, read_trials, run_study

WALL_CLOCK = {"wall_time_s"}

LAB_WORLD = """\
schema: 1
name: lab
physical:
  boundary: [[-3, -3], [3, -3], [3, 3], [-3, 3]]
  obstacles:
    - [[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]]
  moving_obstacles:
    - motion: trajectory
      trajectory: ../common-csv/visitor.csv
      radius_m: 0.3
      loop: true
virtual:
  boundary: [[-8, -8], [8, -8], [8, 8], [-8, 8]]
path:
  model: file
  file: paths/route.csv
"""


def lab(tmp_path: Path) -> Path:
    """A world in lab/ that names a CSV below it and one beside its folder."""
    (tmp_path / "lab" / "paths").mkdir(parents=True)
    (tmp_path / "common-csv").mkdir()
    (tmp_path / "lab" / "paths" / "route.csv").write_text(
        "x,y\n0,0\n5,0\n5,5\n-5,5\n-5,-5\n4,-6\n")
    rows = [f"{-2 + 0.01 * i:.2f},-2" for i in range(400)]
    (tmp_path / "common-csv" / "visitor.csv").write_text("\n".join(rows) + "\n")
    world = tmp_path / "lab" / "lab.yaml"
    world.write_text(LAB_WORLD)
    return world


def comparable(rows):
    return [{k: v for k, v in r.items() if k not in WALL_CLOCK} for r in rows]


def test_world_files_names_every_file_the_world_reads(tmp_path):
    world = lab(tmp_path)
    assert world_files(world) == [world, tmp_path / "lab" / "paths" / "route.csv",
                                  tmp_path / "common-csv" / "visitor.csv"]


def test_a_bundle_loads_elsewhere_into_the_same_world(tmp_path):
    world = lab(tmp_path)
    bundle = bundle_world(world)
    assert [p for p, _, _ in bundle.files] == [str(world), str(tmp_path / "lab/paths/route.csv"),
                                               str(tmp_path / "common-csv/visitor.csv")]
    for _, data, sha in bundle.files:
        assert hashlib.sha256(data).hexdigest() == sha
    here = load_world(world)
    shutil.rmtree(tmp_path / "lab")  # the worker's machine has none of the files
    shutil.rmtree(tmp_path / "common-csv")
    again = load_bundle(bundle)
    assert again.name == "lab" and again.label == here.label
    assert again.physical.moving_obstacles[0].trajectory.shape == (400, 2)
    assert np.array_equal(again.physical.moving_obstacles[0].trajectory,
                          here.physical.moving_obstacles[0].trajectory)
    assert not list(tmp_path.iterdir())  # and it wrote nothing


def test_a_corrupted_bundle_is_refused(tmp_path):
    bundle = bundle_world(lab(tmp_path))
    rel, data, sha = bundle.files[1]
    bad = WorldBundle((bundle.files[0], (rel, data.replace(b"5,5", b"5,6"), sha),
                       bundle.files[2]))
    with pytest.raises(WorldError, match="route.csv.*does not match its SHA-256"):
        load_bundle(bad)


def test_real_scheduler_and_worker_in_other_folders_equal_the_serial_run(tmp_path, monkeypatch):
    pytest.importorskip("dask.distributed")
    lab(tmp_path)
    monkeypatch.chdir(tmp_path)
    study = Study(worlds=("lab/lab.yaml",),  # relative: meaningless in the worker's folder
                  controllers=(ControllerSpec(name="vispoly"), ControllerSpec(name="arc")),
                  paths=3, seed=5)
    serial = run_study(study, tmp_path / "serial", workers=1, slots=2)
    assert len(serial) == 6 and all(r["status"] == "ok" for r in serial)

    with local_cluster(tmp_path / "cluster", 1) as cluster:
        remote = run_study(study, tmp_path / "remote", scheduler=cluster.address, slots=2)
    assert comparable(remote) == comparable(serial)


def test_included_environments_and_recorded_walks_travel_with_the_world(tmp_path):
    (tmp_path / "rooms").mkdir()
    (tmp_path / "rooms" / "room.yaml").write_text(
        "schema: 1\nenvironment:\n  boundary: [[0, 0], [6, 0], [6, 6], [0, 6]]\n")
    walk = "x,y,t\n" + "".join(f"{0.05 * i},0,{0.1 * i}\n" for i in range(60))
    (tmp_path / "walks").mkdir()
    (tmp_path / "walks" / "walk.csv").write_text(walk)
    (tmp_path / "w").mkdir()
    world = tmp_path / "w" / "w.yaml"
    world.write_text("schema: 1\nphysical: {include: ../rooms/room.yaml}\n"
                     "virtual: {boundary: [[-50, -50], [50, -50], [50, 50], [-50, 50]]}\n"
                     "path: {model: replay, file: ../walks/walk.csv}\n")
    bundle = bundle_world(world)
    assert sorted(Path(p).relative_to(tmp_path).as_posix() for p, _, _ in bundle.files) == [
        "rooms/room.yaml", "w/w.yaml", "walks/walk.csv"]
    assert bundle.includes == (str(tmp_path / "rooms" / "room.yaml"),)
    for folder in ("rooms", "walks", "w"):
        shutil.rmtree(tmp_path / folder)
    from walker.paths import generate_trial

    again = load_bundle(bundle)
    assert len(generate_trial(again, 0, 0).entries) > 0


# --- who can reach the cluster (docs/model.md#clusters) ------------------------------------------
def _listening(pid: int) -> list[str]:
    """The local addresses of the TCP sockets process ``pid`` listens on (from /proc)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    out = []
    for table, width in (("tcp", 8), ("tcp6", 32)):
        for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
            f = line.split()
            if f[3] == "0A" and f[9] in inodes:  # state LISTEN
                hexip, port = f[1].split(":")
                raw = bytes.fromhex(hexip)
                if width == 8:
                    ip = ".".join(str(b) for b in raw[::-1])
                else:  # four little-endian 32-bit words
                    words = [raw[i:i + 4][::-1] for i in range(0, 16, 4)]
                    ip = ipaddress.IPv6Address(b"".join(words)).compressed
                out.append(f"{ip}:{int(port, 16)}")
    return out


def _tree(pid: int) -> list[int]:
    """``pid`` and every process below it."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        for task in Path(f"/proc/{p}/task").iterdir():
            children = (task / "children").read_text().split()
            todo += [int(c) for c in children]
    return out


def _certificates(folder: Path) -> ClusterTLS:
    """A certificate authority and one certificate for 127.0.0.1 signed by it (openssl)."""
    openssl = shutil.which("openssl")
    if openssl is None:
        pytest.skip("openssl is not installed")
    folder.mkdir()

    def run(*args: str) -> None:
        subprocess.run([openssl, *args], cwd=folder, check=True, capture_output=True)

    run("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out", "ca.pem",
        "-days", "2", "-subj", "/CN=walker-test-ca")
    run("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "node.key", "-out", "node.csr",
        "-subj", "/CN=127.0.0.1")
    (folder / "ext.cnf").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    run("x509", "-req", "-in", "node.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
        "-CAcreateserial", "-out", "node.pem", "-days", "2", "-extfile", "ext.cnf")
    return ClusterTLS(str(folder / "ca.pem"), str(folder / "node.pem"), str(folder / "node.key"))


def test_a_tls_cluster_on_loopback_runs_the_same_trials_and_refuses_plain_clients(tmp_path):
    pytest.importorskip("dask.distributed")
    if not Path("/proc/net/tcp").exists():
        pytest.skip("needs Linux /proc")
    tls = _certificates(tmp_path / "certs")
    lab(tmp_path)
    world = str(tmp_path / "lab" / "lab.yaml")
    args = ["run", world, "--controller", "s2c", "--paths", "2", "--slots", "1"]
    serial = subprocess.run([sys.executable, "-m", "walker.cli", *args, "--workers", "1",
                             "--out", str(tmp_path / "serial")], capture_output=True, text=True,
                            timeout=300)
    assert serial.returncode == 0, serial.stderr
    with local_cluster(tmp_path / "cluster", 1, tls=tls) as cluster:
        assert cluster.address.startswith("tls://127.0.0.1:")
        found = [addr for proc in cluster.processes for pid in _tree(proc.pid)
                 for addr in _listening(pid)]
        # the scheduler, the nanny, the worker and their HTTP servers: loopback only
        assert len(found) >= 4 and all(a.startswith("127.0.0.1:") for a in found), found
        tls_args = ["--scheduler", cluster.address, "--tls-ca-file", tls.ca_file,
                    "--tls-cert", tls.cert, "--tls-key", tls.key]
        remote = subprocess.run([sys.executable, "-m", "walker.cli", *args, *tls_args,
                                 "--out", str(tmp_path / "remote")], capture_output=True,
                                text=True, timeout=300)
        assert remote.returncode == 0, remote.stderr
        plain = subprocess.run([sys.executable, "-m", "walker.cli", *args, "--scheduler",
                                cluster.address, "--out", str(tmp_path / "plain")],
                               capture_output=True, text=True, timeout=120)
    assert comparable(read_trials(tmp_path / "remote" / "trials.csv")) == comparable(
        read_trials(tmp_path / "serial" / "trials.csv"))
    assert plain.returncode == 2
    [line] = plain.stderr.strip().splitlines()
    assert "cannot reach the Dask scheduler" in line and "--tls-ca-file" in line, line
    assert not (tmp_path / "plain" / "trials.csv").exists() or not read_trials(
        tmp_path / "plain" / "trials.csv")


def test_tls_options_are_checked_before_anything_runs(tmp_path):
    world = lab(tmp_path)
    base = [sys.executable, "-m", "walker.cli", "run", str(world), "--controller", "s2c",
            "--paths", "1", "--out", str(tmp_path / "o")]
    (tmp_path / "ca.pem").write_text("x")
    cases = {
        "without a tls scheduler": (["--tls-ca-file", str(tmp_path / "ca.pem"), "--tls-cert",
                                     str(tmp_path / "ca.pem"), "--tls-key",
                                     str(tmp_path / "ca.pem")], "are for a tls:// --scheduler"),
        "not all three": (["--scheduler", "tls://127.0.0.1:1", "--tls-ca-file",
                           str(tmp_path / "ca.pem")], "go together"),
        "a missing file": (["--scheduler", "tls://127.0.0.1:1", "--tls-ca-file",
                            str(tmp_path / "ca.pem"), "--tls-cert", str(tmp_path / "no.pem"),
                            "--tls-key", str(tmp_path / "ca.pem")],
                           f"--tls-cert {tmp_path / 'no.pem'}: cannot read it"),
    }
    for name, (extra, message) in cases.items():
        proc = subprocess.run([*base, *extra], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2, (name, proc.stderr)
        [line] = proc.stderr.strip().splitlines()
        assert message in line, (name, line)
    assert not (tmp_path / "o" / "trials.csv").exists()
