"""A Griffe extension for the API pages: the docstrings' reStructuredText bits, as Markdown.

The package's docstrings are numpy style with Sphinx roles (``:func:`~coverage_ctrl.simulate```)
and, in two module docstrings, simple reStructuredText tables. mkdocstrings renders docstrings as
Markdown, where both would print as written; this extension (``mkdocs.yml``: the Python handler's
``extensions``) rewrites them before rendering:

* a role becomes an optional cross-reference: a link to the object's entry where the API pages
  have one, its name in code otherwise (never a warning, so ``mkdocs build --strict`` stays
  meaningful for the pages' own links). ``~`` shows the last component only; a relative target
  (``.core``) is taken from the object's package, a bare one (``inputs``) from the object itself,
  then its module;
* a simple table (``====  ====`` borders) becomes a Markdown table;
* a module-level constant's Sphinx-style ``#:`` comment becomes its docstring.

>>> print(roles(":func:`~coverage_ctrl.simulate` and :mod:`coverage_ctrl.apps.sweep`", "m", "m"))
<autoref identifier="coverage_ctrl.simulate" optional><code>simulate</code></autoref> and \
<autoref identifier="coverage_ctrl.apps.sweep" optional><code>coverage_ctrl.apps.sweep</code></autoref>
>>> print(roles(":mod:`~.core`, :meth:`inputs`", "pkg.sub", "pkg.sub.Thing", package="pkg.sub"))
<autoref identifier="pkg.sub.core" optional><code>core</code></autoref>, \
<autoref identifier="pkg.sub.Thing.inputs" slug="pkg.sub.inputs" optional><code>inputs</code></autoref>
>>> print(roles(":meth:`Region.slack <coverage_ctrl.Region.slack>`", "m", "m"))
<autoref identifier="coverage_ctrl.Region.slack" optional><code>Region.slack</code></autoref>
>>> print(tables('''Intro:
...
... =====  ==========
... name   what
... =====  ==========
... ``a``  one, and
...        more
... ``b``  two
... =====  ==========
...
... After.'''))
Intro:
<BLANKLINE>
| name | what |
| --- | --- |
| ``a`` | one, and more |
| ``b`` | two |
<BLANKLINE>
After.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:func|class|meth|attr|mod|data|obj|exc|const):`(~?)([^`]+)`")
BORDER = re.compile(r"^(\s*)=+(?:\s+=+)+\s*$")


def _target(name: str, module: str, owner: str, package: str) -> tuple[str, str | None]:
    """The identifier a role names, and a second candidate (or None)."""
    if name.startswith("."):
        return f"{package}{name}", None
    if "." in name:
        return name, None
    return f"{owner}.{name}", (f"{module}.{name}" if owner != module else None)


def roles(text: str, module: str, owner: str, package: str | None = None) -> str:
    """``text`` with every Sphinx role replaced by an optional autorefs cross-reference."""

    def link(m: re.Match) -> str:
        tilde, name = m.group(1), m.group(2).strip()
        explicit = re.fullmatch(r"(.*?)\s*<([^<>]+)>", name, re.S)  # :func:`title <target>`
        title, name = (explicit.group(1), explicit.group(2).strip()) if explicit else (None, name)
        ident, slug = _target(name, module, owner, package or module.rpartition(".")[0])
        shown = title or (name.lstrip(".").rsplit(".", 1)[-1] if tilde else name)
        slug_attr = f' slug="{slug}"' if slug else ""
        return f'<autoref identifier="{ident}"{slug_attr} optional><code>{shown}</code></autoref>'

    return ROLE.sub(link, text)


def tables(text: str) -> str:
    """``text`` with every simple reStructuredText table as a Markdown table."""
    lines, out, i = text.split("\n"), [], 0
    while i < len(lines):
        m = BORDER.match(lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        border = lines[i]
        starts = [s.start() for s in re.finditer(r"=+", border)]
        j, rows, header, borders = i + 1, [], None, 1
        while j < len(lines):
            line = lines[j]
            if BORDER.match(line):
                borders += 1
                if borders == 2 and j + 1 < len(lines) and lines[j + 1].strip() and not BORDER.match(lines[j + 1]):
                    # a header border: the rows so far were the header
                    header, rows = rows, []
                    j += 1
                    continue
                break
            cells = [line[a:b].strip() for a, b in zip(starts, [*starts[1:], None], strict=True)]
            if rows and not cells[0]:
                rows[-1] = [f"{old} {new}".strip() for old, new in zip(rows[-1], cells, strict=True)]
            else:
                rows.append(cells)
            j += 1
        head = header[0] if header else [""] * len(starts)
        out.append("| " + " | ".join(head) + " |")
        out.append("|" + " --- |" * len(starts))
        out.extend("| " + " | ".join(r) + " |" for r in rows)
        i = j + 1
    return "\n".join(out)


def sphinx_comment(lines: list[str], lineno: int | None) -> str | None:
    r"""The ``#:`` comment above line ``lineno`` (1-based) of ``lines``: an attribute's Sphinx-style docstring.

    >>> sphinx_comment(["x = 1", "#: The answer,", "#: in units.", "ANSWER = 42"], 4)
    'The answer,\nin units.'
    >>> sphinx_comment(["# not this one", "OTHER = 1"], 2) is None
    True
    """
    if not lineno:
        return None
    found = []
    i = lineno - 2
    while i >= 0 and lines[i].lstrip().startswith("#:"):
        found.append(lines[i].lstrip()[2:].strip())
        i -= 1
    return "\n".join(reversed(found)) or None


class RestructuredTextBits(griffe.Extension):
    """Rewrite roles and simple tables in every docstring Griffe loads (see the module docstring)."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is None and obj.is_attribute:
            comment = sphinx_comment(obj.module.lines, obj.lineno)
            if comment:
                obj.docstring = griffe.Docstring(comment, lineno=obj.lineno, parent=obj)
        if obj.docstring is None:
            return
        module = obj.module.path if not obj.is_module else obj.path
        owner = obj.path if obj.is_class or obj.is_module else obj.parent.path if obj.parent else module
        package = obj.path if obj.is_module and obj.is_init_module else module.rpartition(".")[0]
        obj.docstring.value = roles(tables(obj.docstring.value), module, owner, package)
