"""A griffe extension for the API reference: the docstrings are written in SB3's Sphinx style, whose
cross-reference roles (``:class:`Name```, ``:func:`~mod.name```) and ``::`` literal-block markers mean nothing to
Markdown. Roles become inline code (the last dotted part where Sphinx's ``~`` asks for it), a paragraph that
ends in ``::`` ends in ``:`` and a ``::`` line of its own goes (the indented block after it already renders
as code)."""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|data|attr|exc|obj|const):`(~?)([^`]+)`")
LITERAL_BLOCK = re.compile(r"(?<=\S)::$", re.MULTILINE)
LITERAL_BLOCK_ALONE = re.compile(r"^[ \t]*::[ \t]*\n", re.MULTILINE)


def markdown_roles(text: str) -> str:
    """``text`` with Sphinx roles as inline code and ``::`` block markers as ``:``."""

    def code(match: re.Match[str]) -> str:
        target = match.group(2)
        return f"`{target.rsplit('.', 1)[-1] if match.group(1) else target}`"

    return LITERAL_BLOCK.sub(":", LITERAL_BLOCK_ALONE.sub("", ROLE.sub(code, text)))


class SphinxRoles(griffe.Extension):
    """Rewrite each docstring once, as its object is loaded."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = markdown_roles(obj.docstring.value)
