"""One reproduced item of the thesis (:class:`Entry`) and the page of them (:func:`render_page`).

An entry is what the thesis claims (quoted as a number or a shape), our numbers side by side
(a table), our figures (matplotlib figures, drawn like the thesis' ones) and a verdict:
``"reproduced"``, ``"better"`` or ``"differs"`` (:data:`VERDICTS`), with the reason.
:func:`render_page` renders the entries into one Markdown string; writing it (and saving the
figures) is the job of the ``youbot reproduce`` command.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from youbot_model.exceptions import OptionError

__all__ = ["VERDICTS", "Entry", "format_number", "markdown_table", "render_page"]

#: The verdicts an entry can have.
VERDICTS = ("reproduced", "better", "differs")


@dataclass
class Entry:
    """One reproduced item of the thesis.

    Attributes:
        key: the thesis' name of the item, e.g. ``"Table 3-1"``, ``"Eq. (66)"``, ``"Fig. 4-9"``.
        title: one line on what it is.
        claim: the thesis' claim, quoted as a number or a shape.
        columns: the headers of :attr:`rows`.
        rows: our numbers side by side with the thesis' (each row as long as ``columns``).
        verdict: one of :data:`VERDICTS`.
        why: one sentence on the verdict.
        figures: file name (``*.png``) → matplotlib ``Figure`` drawn like the thesis' figure.
        notes: more text under the table (Markdown), or ``""``.
    """

    key: str
    title: str
    claim: str
    columns: tuple[str, ...]
    rows: list[tuple[Any, ...]]
    verdict: str
    why: str
    figures: dict[str, Any] = field(default_factory=dict)
    notes: str = ""

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise OptionError(f"verdict: expected one of {', '.join(VERDICTS)}, got {self.verdict!r}")
        for row in self.rows:
            if len(row) != len(self.columns):
                raise OptionError(f"{self.key}: a row of {len(row)} cells under {len(self.columns)} columns")

    @property
    def anchor(self) -> str:
        """The entry's heading anchor, from :attr:`key` (ASCII letters, digits and dashes)."""
        text = "".join(c if c.isascii() and c.isalnum() else "-" for c in self.key.lower())
        return "-".join(p for p in text.split("-") if p)


def format_number(x: Any) -> str:
    """A table cell: numbers with 4 significant digits (scientific below 1e-3 or from 1e5), the
    rest as ``str``; None as ``—``."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        v = float(x)
        if not math.isfinite(v):
            return str(v)
        if v == 0.0:
            return "0"
        if isinstance(x, int):
            return str(x)
        if 1e-3 <= abs(v) < 1e5:
            return f"{v:.4g}"
        return f"{v:.3e}"
    return str(x).replace("|", "\\|")


def markdown_table(columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A Markdown table of ``rows`` under ``columns`` (cells by :func:`format_number`)."""
    head = "| " + " | ".join(c.replace("|", "\\|") for c in columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    body = ["| " + " | ".join(format_number(c) for c in row) + " |" for row in rows]
    return "\n".join([head, rule, *body])


def render_page(entries: Sequence[Entry], figure_dir: str, preamble: str = "") -> str:
    """The reproduction page: a summary table (one row per entry), then one section per entry.

    Args:
        entries: the entries, in page order.
        figure_dir: the figures' folder relative to the page (e.g. ``"figures/reproduction"``).
        preamble: Markdown between the title and the summary.
    """
    out = ["# Reproducing the thesis, chapters 3 and 4", ""]
    if preamble:
        out += [preamble.rstrip(), ""]
    out += ["| item | what | verdict |", "|---|---|---|"]
    for e in entries:
        out.append(f"| [{e.key}](#{e.anchor}) | {e.title} | **{e.verdict}** |")
    for e in entries:
        out += ["", f"## {e.key}: {e.title} {{#{e.anchor}}}", "", f"**The thesis:** {e.claim}", ""]
        if e.rows:
            out += [markdown_table(e.columns, e.rows), ""]
        for name in e.figures:
            out += [f"![{e.key}]({figure_dir}/{name})", ""]
        if e.notes:
            out += [e.notes.rstrip(), ""]
        out.append(f"**Verdict: {e.verdict}.** {e.why}")
    return "\n".join(out) + "\n"
