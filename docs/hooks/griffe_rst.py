"""A griffe extension for the API pages: walker's docstrings are numpy style with a few
reStructuredText habits that Markdown does not know. When a docstring is loaded for the site (the
code is not changed):

* a role ``:func:`name``` / ``:class:`~pkg.mod.Name``` becomes the code span `name` / `Name`;
* a paragraph of doctest lines (``>>> ...`` with its output) outside a numpy ``Examples``
  section becomes a fenced ``pycon`` block (Markdown would read ``>>>`` as a quotation);
* a paragraph ending in ``::`` (an RST literal block follows) ends in ``:``.
"""

from __future__ import annotations

import re

import griffe

_ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|data|attr|exc|obj|const|term):`(~?)([^`]+)`")
_SECTION = re.compile(r"^[A-Z][A-Za-z ]+$")


def _role(m: re.Match) -> str:
    target = m.group(2).strip()
    if m.group(1):
        target = target.rsplit(".", 1)[-1]
    return f"`{target}`"


def markdown_docstring(text: str) -> str:
    """The docstring ``text`` with the RST habits above turned into Markdown."""
    text = _ROLE.sub(_role, text)
    lines = text.split("\n")
    out: list[str] = []
    section = ""
    i = 0
    while i < len(lines):
        line = lines[i]
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if _SECTION.match(line.strip()) and nxt.strip() and set(nxt.strip()) == {"-"}:
            section = line.strip()
            out += [line, nxt]
            i += 2
            continue
        if line.lstrip().startswith(">>>") and section != "Examples" and (
                not out or not out[-1].strip()):
            indent = line[: len(line) - len(line.lstrip())]
            block = []
            while i < len(lines) and lines[i].strip():
                block.append(lines[i][len(indent):] if lines[i].startswith(indent) else lines[i])
                i += 1
            out += [f"{indent}```pycon", *(indent + b for b in block), f"{indent}```"]
            continue
        if line.rstrip().endswith("::") and not nxt.strip():
            line = line.rstrip()[:-1]
        out.append(line)
        i += 1
    return "\n".join(out)


class RstHabits(griffe.Extension):
    """Rewrite each object's docstring as it is loaded (see the module notes)."""

    def on_object(self, *, obj: griffe.Object, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = markdown_docstring(obj.docstring.value)

    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        self.on_object(obj=pkg)  # a package's own docstring (on_object sees only members)
