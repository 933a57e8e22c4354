#!/usr/bin/env bash
# The installed package stands alone: build walker's wheel, install it in a fresh venv and use it
# from an empty folder (no checkout on the path): the bundled worlds ship as package data and the
# controllers as walker.controllers. Run from the repository root; CI runs it after the tests.
set -euo pipefail
repo=$(pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python -m pip wheel --quiet --no-deps -w "$work/dist" "$repo"
python3 -m venv "$work/venv"
"$work/venv/bin/python" -m pip install --quiet "$work"/dist/walker-*.whl
mkdir "$work/empty"
cd "$work/empty"
PATH="$work/venv/bin:$PATH"
walker --version
walker list --brief
walker validate "$("$work/venv/bin/python" -c 'import walker; print(walker.bundled_world("exp1"))')"
walker validate "$("$work/venv/bin/python" -c 'import walker; print(walker.bundled_world("rooms/openrdw-L-1"))')"
walker validate "$("$work/venv/bin/python" -c 'import importlib.resources as r; print(r.files("walker.worlds") / "studies" / "room-size.yaml")')"
"$work/venv/bin/python" -c 'import walker.testing as wt; wt.assert_reset(wt.walk(wt.box_world(6, 6), wt.forward(1), physical=(2.25, 0, 0)), within_frames=3)'
walker paper --paths 2 --workers 2 --out runs/paper
test -s runs/paper/paper.md
# the live server ships its page: serve a bundled world, fetch the page and its script, stop
"$work/venv/bin/python" - <<'PY'
import subprocess, sys, urllib.request
import walker
p = subprocess.Popen([sys.executable, "-m", "walker", "serve", str(walker.bundled_world("exp1")),
                      "--controller", "s2c", "--port", "0"], stdout=subprocess.PIPE, text=True)
try:
    url = p.stdout.readline().split(" the page: ")[1].split()[0]
    for path in ("", "app.js"):
        with urllib.request.urlopen(url + path, timeout=30) as r:
            assert r.status == 200 and len(r.read()) > 1000, path
finally:
    p.send_signal(2)
    p.wait(60)
PY
echo "check_wheel: the installed wheel works from an empty folder"
