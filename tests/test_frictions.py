"""Frictions a new user met, through ``walker`` as typed: whole option names, a crashing plugin
named with its file and line, bad path counts in the API, true help texts, and a folder that
held more paths than asked for."""

from __future__ import annotations

import argparse

import pytest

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
