"""A MkDocs hook: the pages whose measurement tables are wider than the text column get the page's whole width
(Material's left navigation hidden there, the table of contents kept). Kept here rather than as front matter, so
the Markdown files read on GitHub without it and ``docs/benchmark.md``, which a script rewrites, is covered too."""

from __future__ import annotations

from typing import Any

WIDE_PAGES = frozenset({"performance.md", "results.md", "tuning.md", "benchmark.md"})


def on_page_markdown(markdown: str, *, page: Any, **kwargs: Any) -> str:
    if page.file.src_uri in WIDE_PAGES:
        page.meta.setdefault("hide", ["navigation"])
    return markdown
