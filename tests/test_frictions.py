"""Frictions a new user met, through ``walker`` as typed: whole option names, a crashing plugin
named with its file and line, bad path counts in the API, true help texts, and a folder that
held more paths than asked for."""

from __future__ import annotations

import argparse
import csv
import textwrap
from pathlib import Path

import pytest

import walker
from walker.cli import build_parser, main

WORLD = """\
schema: 1
name: tiny
physical:
  boundary: [[-3, -3], [3, -3], [3, 3], [-3, 3]]
virtual:
  boundary: [[-8, -8], [8, -8], [8, 8], [-8, 8]]
path:
  model: waypoints
  waypoints: 4
"""


@pytest.fixture
def world(tmp_path) -> str:
    path = tmp_path / "tiny.yaml"
    path.write_text(WORLD)
    return str(path)


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


# --- 1. no abbreviations; a misspelled option or command gets the closest ----------------------
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run", "{w}", "--controller", "none", "--path", "2", "--out", "{o}"],
         "unknown option '--path' (did you mean '--paths'?)"),
        (["run", "{w}", "--controler", "none", "--out", "{o}"],
         "unknown option '--controler' (did you mean '--controller'?)"),
        (["compare", "{w}", "--controller", "none", "--out", "{o}"],
         "unknown option '--controller' (did you mean '--controllers'?)"),
        (["render", "{w}", "--controller", "none", "--paths", "3", "--out", "{o}.gif"],
         "unknown option '--paths' (did you mean '--path'?)"),
        (["run", "{w}", "--controller", "none", "--out={o}", "--seeds=2"],
         "unknown option '--seeds' (did you mean '--seed'?)"),
        (["run", "{w}", "--controller", "none", "--hull", "--out", "{o}"],
         "unknown option '--hull' (did you mean '--hull-check'?)"),
        (["run", "{w}", "--controller", "none", "--colour", "red", "--out", "{o}"],
         "unknown option '--colour' (see 'walker run --help')"),
        (["runn", "{w}"], "unknown command 'runn' (did you mean 'run'?)"),
        (["--verison"], "unknown option '--verison' (did you mean '--version'?)"),
    ],
)
def test_an_abbreviated_or_misspelled_name_is_refused_with_the_closest(
        world, tmp_path, capsys, args, message):
    argv = [a.format(w=world, o=tmp_path / "out") for a in args]
    assert main(argv) == 2
    assert message in _one_error_line(capsys)
    assert not (tmp_path / "out").exists()


def test_every_parser_refuses_abbreviations():
    parser = build_parser()
    [sub] = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    assert not parser.allow_abbrev
    assert [n for n, p in sub.choices.items() if p.allow_abbrev] == []


def test_a_negative_number_is_still_a_value_not_an_option(world, tmp_path, capsys):
    assert main(["run", world, "--controller", "none", "--seed", "-1", "--out",
                 str(tmp_path / "o")]) == 2
    assert "--seed: expected a non-negative integer, got '-1'" in _one_error_line(capsys)


# --- 2. a controller or reset policy that raises: the exception and the user's file and line ---
_PLUGIN = textwrap.dedent("""\
    import numpy as np
    from walker.controllers import BaseController
    from walker.resets import ResetPolicy


    def helper(x):
        return 1 / x


    class Crash(BaseController):
        name = "friction-crash"
        default_reset = "r2fd"
        PARAMS = {}

        def decide(self, obs):
            helper(0)


    class BadReset(ResetPolicy):
        name = "friction-bad-reset"
        PARAMS = {}

        def directions(self, obs, slots):
            raise KeyError("no way out")
""")


@pytest.fixture
def plugin(tmp_path, monkeypatch) -> Path:
    """A user's own plugin file, importable as ``friction_plugin``."""
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "friction_plugin.py").write_text(_PLUGIN)
    monkeypatch.syspath_prepend(str(folder))
    monkeypatch.delitem(__import__("sys").modules, "friction_plugin", raising=False)
    return folder / "friction_plugin.py"


def _statuses(out: Path) -> list[str]:
    with open(out / "trials.csv", newline="") as fh:
        return [r["status"] for r in csv.DictReader(fh)]


def test_a_crashing_controller_is_named_with_its_file_and_line(world, tmp_path, capsys, plugin):
    out = tmp_path / "out"
    assert main(["run", world, "--controller", "friction_plugin:Crash", "--paths", "3",
                 "--workers", "1", "--out", str(out)]) == 1
    cap = capsys.readouterr()
    errors = [line for line in cap.err.splitlines() if line.startswith("walker: error")]
    assert errors == [f"walker: error in trial tiny friction_plugin:Crash path 0 (and 2 more "
                      f"trials): ZeroDivisionError: division by zero (at {plugin}:7 in helper)"]
    assert "3 trials: 0 ok, 3 error" in cap.out
    for status in _statuses(out):  # the innermost frames, the user's code included
        assert status.startswith(f"error: ZeroDivisionError: division by zero (at {plugin}:7 "
                                 "in helper) [")
        assert f"{plugin}:16 in decide: helper(0) | {plugin}:7 in helper: return 1 / x]" in status


def test_a_crashing_registered_reset_policy_is_named_with_its_file_and_line(
        world, tmp_path, capsys, plugin, monkeypatch):
    import friction_plugin

    from walker.resets import RESET_POLICIES

    monkeypatch.setattr(RESET_POLICIES, "_classes", dict(RESET_POLICIES._classes))
    monkeypatch.setattr(RESET_POLICIES, "_entries", dict(RESET_POLICIES._entries))
    walker.register_reset_policy(friction_plugin.BadReset)
    out = tmp_path / "out"
    assert main(["run", world, "--controller", "none", "--reset", "friction-bad-reset",
                 "--paths", "2", "--workers", "1", "--out", str(out)]) == 1
    errors = [line for line in capsys.readouterr().err.splitlines()
              if line.startswith("walker: error")]
    assert errors == [f"walker: error in trial tiny none[reset=friction-bad-reset] path 0 (and 1 "
                      f"more trial): KeyError: 'no way out' (at {plugin}:24 in directions)"]


# --- 3. the API refuses path counts the command line refuses ------------------------------------
@pytest.mark.parametrize(
    ("paths", "message"),
    [
        (0, "paths: expected 1 to 1,000,000 paths, got 0"),
        (-3, "paths: expected 1 to 1,000,000 paths, got -3"),
        ([], "an empty list of path indices"),
        ([2, -1], "expected path indices (non-negative integers), got -1 in the list"),
        ([1.5], "got 1.5 in the list"),
        (2.0, "expected a number of paths or a list of path indices, got 2.0"),
        (True, "got True"),
    ],
)
def test_simulate_refuses_bad_paths(world, paths, message):
    with pytest.raises(walker.ConfigError, match=__import__("re").escape(message)):
        walker.simulate(world, "none", paths=paths)


def test_simulate_takes_a_list_of_paths(world):
    assert [r.path for r in walker.simulate(world, "none", paths=(2, 0))] == [2, 0]


# --- 4. help texts that say what is true ---------------------------------------------------------
def test_run_help_names_what_run_writes(world, tmp_path, capsys):
    assert main(["run", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "trials.csv" in text and "study.json" in text and "report.md" not in text
    out = tmp_path / "out"
    assert main(["run", world, "--controller", "none", "--paths", "1", "--workers", "1",
                 "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "study.json", "trials.csv"]
    assert main(["compare", "--help"]) == 0
    assert "report.md" in capsys.readouterr().out


def test_list_paths_shows_a_file_parameter_as_a_file_name(capsys):
    assert main(["list", "paths"]) == 0
    out = capsys.readouterr().out
    assert "file = ''  (a file name)" in out and "(a number)" not in out


def test_a_world_files_path_file_must_be_a_file_name(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(WORLD.replace("  model: waypoints\n  waypoints: 4\n", "  model: file\n  file: 3\n"))
    assert main(["validate", str(bad)]) == 2
    assert f"{bad}:9 path.file: expected a file name, got 3" in _one_error_line(capsys)


def test_the_world_positional_is_world_everywhere(capsys):
    parser = build_parser()
    [sub] = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    worlds = {name: a.metavar for name, p in sub.choices.items() for a in p._actions
              if a.dest in ("world", "worlds") and name != "validate"}  # validate: FILE_OR_DIR
    assert set(worlds) >= {"run", "compare", "render", "plot", "plot-world"}
    assert set(worlds.values()) == {"WORLD"}
    assert main(["plot-world", "--help"]) == 0
    assert capsys.readouterr().out.split("\n\n")[0].rstrip().endswith("WORLD")


# --- 5. a folder that held more paths than asked for ---------------------------------------------
def test_compare_into_a_folder_of_more_paths_says_it_reports_them_all(world, tmp_path, capsys):
    out = tmp_path / "out"
    args = ["compare", world, "--controllers", "none,s2c", "--workers", "1", "--out", str(out)]
    assert main([*args, "--paths", "4"]) == 0
    first = capsys.readouterr()
    assert "4 paired paths" in first.out and "already held" not in first.err
    assert main([*args, "--paths", "2"]) == 0
    cap = capsys.readouterr()
    assert (f"walker: note: {out} already held 4 paths per world of this study: the results "
            "below cover all 4, not the 2 asked for (a new --out folder holds only 2)") in cap.err
    assert "4 paired paths" in cap.out and "8 trials: 8 ok" in cap.out
