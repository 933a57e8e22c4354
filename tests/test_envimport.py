"""``walker import``: environment files from the authors' and OpenRDW's text formats
(docs/world-format.md#import): round trips and one-line errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import walker
from walker.cli import main
from walker.errors import WorldError
from walker.files.envimport import openrdw_text, pasumi_text, read_openrdw, read_pasumi
from walker.files.worldfile import load_environment

ROOT = Path(__file__).resolve().parents[1]
# the authors' Exp 2 physical room: envs/phys_xml/obstacles/grand_demo.txt in pasumi/pasumi
GRAND_DEMO = "-4.5,-4.5\n-2.5,-4.5\n-2.5,-2.5\n-4.5,-2.5\n//\n-2.0,-1.0\n2.0,-1.0\n2.0,1.0\n" \
             "-2.0,1.0\n//\n-2.0,4.0\n2.0,4.0\n2.0,5.0\n-2.0,5.0"
SMALL_SQUARE = "-5.0,-5.0\n5.0,-5.0\n5.0,5.0\n-5.0,5.0"


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def same_geometry(a, b) -> bool:
    return (np.array_equal(a.boundary, b.boundary) and len(a.obstacles) == len(b.obstacles)
            and all(np.array_equal(x, y) for x, y in zip(a.obstacles, b.obstacles, strict=True)))


def test_import_the_authors_exp2_room(tmp_path, capsys):
    b = write(tmp_path / "small_square.txt", SMALL_SQUARE)
    o = write(tmp_path / "grand_demo.txt", GRAND_DEMO)
    out = tmp_path / "envs" / "exp2.yaml"
    assert main(["import", "pasumi", str(b), str(o), "--out", str(out)]) == 0
    assert "a boundary of 4 vertices and 3 obstacles" in capsys.readouterr().out
    env = load_environment(out)
    exp2 = walker.load_world(ROOT / "worlds/exp2.yaml").physical
    assert same_geometry(env, exp2)


@pytest.mark.parametrize("room", ["exp1", "exp2"])
@pytest.mark.parametrize("fmt", ["pasumi", "openrdw"])
def test_round_trip(tmp_path, room, fmt):
    """export → import → the same geometry, for the paper's rooms and OpenRDW's."""
    for side in ("physical", "virtual"):
        env = getattr(walker.load_world(ROOT / f"worlds/{room}.yaml"), side)
        _round_trip(tmp_path, env, fmt)


@pytest.mark.parametrize("room", sorted((ROOT / "worlds/environments").glob("openrdw-*.yaml")),
                         ids=lambda p: p.stem)
def test_round_trip_openrdw_rooms(tmp_path, room):
    env = load_environment(room)
    for fmt in ("pasumi", "openrdw"):
        _round_trip(tmp_path, env, fmt)


def _round_trip(tmp_path, env, fmt):
    out = tmp_path / f"{fmt}.yaml"
    if fmt == "pasumi":
        bt, ot = pasumi_text(env.boundary, env.obstacles)
        files = [write(tmp_path / "b.txt", bt), write(tmp_path / "o.txt", ot)]
    else:
        files = [write(tmp_path / "space.txt", openrdw_text(env.boundary, env.obstacles))]
    assert main(["import", fmt, *map(str, files), "--out", str(out)]) == 0
    assert same_geometry(load_environment(out), env)


def test_pasumi_formats(tmp_path):
    b = write(tmp_path / "b.txt", SMALL_SQUARE + "\n")
    assert read_pasumi(b).obstacles == []
    assert read_pasumi(b, write(tmp_path / "empty.txt", "")).obstacles == []
    g = read_pasumi(b, write(tmp_path / "o.txt", "1,1\n2,1\n2,2\n//\n"))  # trailing terminator
    assert g.obstacles == [[(1, 1), (2, 1), (2, 2)]]
    # a clockwise pentagon (as in grand_demo2.txt) is kept as written and normalised on loading
    g = read_pasumi(b, write(tmp_path / "cw.txt", "0,1\n1,0\n0,-1\n-1,-1\n-1,0.5"))
    assert g.obstacles[0][0] == (0, 1)


def test_openrdw_format(tmp_path):
    g = read_openrdw(write(tmp_path / "s.txt", f"{SMALL_SQUARE}\n\n\n1,1\n2,1\n2,2\n\n-1,-1\n"
                           "-2,-1\n-2,-2\n-1,-2\n"))
    assert len(g.boundary) == 4 and [len(o) for o in g.obstacles] == [3, 4]


@pytest.mark.parametrize(("fmt", "texts", "match"), [
    ("pasumi", [SMALL_SQUARE, "1,1\n2,1\n2;2\n"], r"^o.txt:3: expected a vertex 'x,y' \(two finite "
     r"numbers within ±1e\+06 m\), got '2;2'$"),
    ("pasumi", [SMALL_SQUARE, "1,1\n2,1\n//\n3,3\n4,3\n4,4"], r"^o.txt:1: obstacle 1 has 2 "
     r"vertices; expected at least 3$"),
    ("pasumi", [SMALL_SQUARE, "1,1\n//\n//\n"], r"^o.txt:1: obstacle 1 has 1 vertices"),
    ("pasumi", [SMALL_SQUARE, "//\n1,1\n"], r"^o.txt:1: obstacle 1 ends before it has a vertex$"),
    ("pasumi", ["0,0\n1,0\n", ""], r"^b.txt:1: the boundary has 2 vertices; expected at least 3$"),
    ("pasumi", ["0,0\n1,0\nnan,1\n"], r"^b.txt:3: expected a vertex 'x,y'"),
    ("pasumi", [SMALL_SQUARE, "1,1\n2,1\n2,2\n//\n-1,-1\n1,1\n1,-1\n-1,1\n"],
     r"^o.txt:5: obstacle 2: polygon is invalid \(self-intersection at \(0, 0\)\); expected a "
     r"simple ring"),
    ("pasumi", [SMALL_SQUARE, "4,4\n6,4\n6,6\n4,6\n"], r"^o.txt:1: obstacle 1: obstacle crosses "
     r"boundary"),
    ("pasumi", [SMALL_SQUARE, "1,1\n3,1\n3,3\n//\n2,2\n4,2\n4,4\n"], r"^o.txt:5: obstacle 2: "
     r"obstacle overlaps obstacles\[0\]"),
    ("pasumi", ["0,0\n1,0\n1,1\n1,1\n"], r"^b.txt:4: the boundary: vertex 3 \(1, 1\) repeats "
     r"vertex 2"),
    ("openrdw", [f"{SMALL_SQUARE}\n\n1,1\n2,1\n"], r"^s.txt:6: obstacle 1 \(a block of lines "
     r"6–7\) has 2 vertices; expected at least 3$"),
    ("openrdw", ["\n\n"], r"^s.txt: has no 'x,y' lines"),
    ("openrdw", ["0,0\n1,0,0\n"], r"^s.txt:2: expected a vertex 'x,y'"),
])
def test_malformed_input_is_one_line(tmp_path, monkeypatch, capsys, fmt, texts, match):
    monkeypatch.chdir(tmp_path)
    names = ["b.txt", "o.txt"] if fmt == "pasumi" else ["s.txt"]
    files = [str(write(tmp_path / n, t)) for n, t in zip(names, texts, strict=False)]
    files = [Path(f).name for f in files]
    reader = read_pasumi if fmt == "pasumi" else read_openrdw
    with pytest.raises(WorldError, match=match):
        reader(*files)
    assert main(["import", fmt, *files, "--out", "x.yaml"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("walker: error: ") and "\n" not in err
    assert not (tmp_path / "x.yaml").exists()


def test_import_usage_errors(tmp_path, capsys):
    b = write(tmp_path / "b.txt", SMALL_SQUARE)
    assert main(["import", "openrdw", str(b), str(b), "--out", str(tmp_path / "x.yaml")]) == 2
    assert main(["import", "pasumi", str(b), str(b), str(b), "--out", "x.yaml"]) == 2
    assert main(["import", "pasumi", str(tmp_path / "nope.txt"), "--out", "x.yaml"]) == 2
    assert "nope.txt: cannot read the file: No such file or directory" in capsys.readouterr().err


def test_without_out_the_file_goes_to_stdout_and_a_world_includes_it(tmp_path, capsys):
    space = write(tmp_path / "lab.txt", openrdw_text(*_square_with_box()))
    assert main(["import", "openrdw", str(space)]) == 0
    text = capsys.readouterr().out
    assert text.startswith("# Imported by 'walker import openrdw' from lab.txt\nschema: 1\n")
    assert 'name: "lab"' in text
    env = write(tmp_path / "lab.yaml", text)
    world = write(tmp_path / "w.yaml", "schema: 1\nphysical: {include: lab.yaml}\nvirtual: "
                  "{include: " + str(ROOT / "worlds/environments/openrdw-open.yaml") + "}\n"
                  "path: {model: random_turn, length_m: 20}\n")
    assert main(["validate", str(env), str(world)]) == 0
    w = walker.load_world(world)
    assert len(w.physical.obstacles) == 1


def _square_with_box():
    return ([(-5.0, -5.0), (5.0, -5.0), (5.0, 5.0), (-5.0, 5.0)],
            [[(1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)]])
