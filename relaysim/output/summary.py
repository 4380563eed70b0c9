"""summary.md: the run's tables in Markdown with its plots linked."""

from __future__ import annotations

from dataclasses import dataclass, field

import pandas as pd

from .tables import markdown

MAX_ROWS = 60
"""Rows of a table shown in summary.md before it is cut (the CSV always has every row)."""


@dataclass
class Summary:
    """Sections of a Markdown report, written last so a complete file means a complete run."""

    title: str
    lines: list[str] = field(default_factory=list)

    def text(self, *paragraphs: str) -> None:
        for p in paragraphs:
            self.lines += [p, ""]

    def table(
        self,
        heading: str,
        df: pd.DataFrame,
        note: str = "",
        floatfmt: str = ".6g",
        max_rows: int | None = MAX_ROWS,
    ) -> None:
        """A Markdown table; beyond ``max_rows`` rows only the first ``max_rows`` are shown,
        with a line saying how many rows the full table (the CSV of that name) has."""
        self.lines += [f"## {heading}", ""]
        if note:
            self.lines += [note, ""]
        if max_rows is not None and len(df) > max_rows:
            self.lines += [
                f"_The first {max_rows} of {len(df)} rows; all of them are in `{heading}`._",
                "",
            ]
            df = df.head(max_rows)
        self.lines += [markdown(df, floatfmt), ""]

    def image(self, caption: str, filename: str) -> None:
        self.lines += [f"![{caption}]({filename})", ""]

    def render(self) -> str:
        return "\n".join([f"# {self.title}", ""] + self.lines).rstrip() + "\n"


__all__ = ["Summary", "MAX_ROWS"]
