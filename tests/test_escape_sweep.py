"""The any-room rules must not cost resets (docs/model.md#escape): wherever the rules without the
reset escape finish, walker's defaults need at most 1.05 × their median resets + 1. The full sweep
over OpenRDW's rooms is ``scripts/escape_sweep.py``; here the cells that failed before the escape
waited for a repeating policy (a 60° corner with the 2:1 turn) and one it rescues (R2C)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def sweep():
    spec = importlib.util.spec_from_file_location("escape_sweep", ROOT / "scripts/escape_sweep.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize(("room", "controller", "reset", "model", "params"), [
    ("openrdw-triangle-1", "s2c", "two_one", "straight", ["s2c.mode=rdwt", "s2c.center=origin"]),
    ("openrdw-triangle-2", "messinger_apf", "r2c", None, []),
])
def test_the_default_rules_cost_no_resets(sweep, tmp_path, capsys, room, controller, reset,
                                          model, params):
    argv = ["--rooms", str(ROOT / "worlds/rooms" / f"{room}.yaml"), "--controllers", controller,
            "--resets", reset, "--paths", "8", "--workers", "1", "--out", str(tmp_path / "t.md")]
    argv += ["--model", model] if model else []
    for p in params:
        argv += ["--param", p]
    assert sweep.main(argv) == 0, capsys.readouterr().out
    assert "0 of 1 cells" in capsys.readouterr().out
