"""Docstrings read ``|x|`` as the modulus of x, as ``help()`` shows it; reStructuredText would
read it as a substitution. This extension escapes each ``|`` of a docstring's prose (not in
``inline literals`` nor in literal blocks) before numpydoc parses the docstring, so the page
shows what ``help()`` shows. The package's docstrings use no substitutions and no tables."""

from __future__ import annotations

import re
from typing import Any

from sphinx.application import Sphinx

# An inline literal (``...``), kept as it is; the rest is prose.
_LITERAL = re.compile(r"(``.+?``)")


def _escape_line(line: str) -> str:
    parts = _LITERAL.split(line)
    return "".join(p if i % 2 else p.replace("|", r"\|") for i, p in enumerate(parts))


def escape(lines: list[str]) -> list[str]:
    """The docstring's lines with every prose ``|`` escaped; a literal block (the indented
    lines after a line ending in ``::``) is left alone."""
    out: list[str] = []
    block_indent: int | None = None   # the indent of the paragraph that opened a block
    expect_block, prev_indent = False, 0
    for line in lines:
        stripped = line.strip()
        indent = len(line) - len(line.lstrip())
        if block_indent is not None:
            if stripped and indent <= block_indent:
                block_indent = None
            else:
                out.append(line)
                continue
        if expect_block and stripped:
            expect_block = False
            if indent > prev_indent:
                block_indent = prev_indent
                out.append(line)
                continue
        if stripped.endswith("::"):
            expect_block, prev_indent = True, indent
        out.append(_escape_line(line))
    return out


def _process(app: Sphinx, what: str, name: str, obj: Any, options: Any,
             lines: list[str]) -> None:
    lines[:] = escape(lines)


def setup(app: Sphinx) -> dict[str, Any]:
    # Before numpydoc's handler (priority 500), which parses the docstring's sections.
    app.connect("autodoc-process-docstring", _process, priority=100)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
