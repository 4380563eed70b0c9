"""summary.md: the run's tables in Markdown with its plots linked."""

from __future__ import annotations

from dataclasses import dataclass, field

import pandas as pd

from .tables import markdown

MAX_ROWS = 60
"""Rows of a table shown in summary.md before it is cut (the CSV always has every row)."""


@dataclass
class Summary:
    """Sections of a Markdown report, written last so a complete file means a complete run.

    Parameters
    ----------
    title : str
        The level-1 heading.
    lines : list of str
        The Markdown lines after the title, appended to by the methods.
    """

    title: str
    lines: list[str] = field(default_factory=list)

    def text(self, *paragraphs: str) -> None:
        """Add paragraphs, each followed by a blank line.

        Parameters
        ----------
        *paragraphs : str
            Markdown text.
        """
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
        """A Markdown table under a level-2 heading.

        Beyond ``max_rows`` rows only the first ``max_rows`` are shown, with a line saying
        how many rows the full table (the CSV of that name) has.

        Parameters
        ----------
        heading : str
            The heading (the CSV's file name).
        df : pandas.DataFrame
            The table.
        note : str, default ""
            A paragraph between the heading and the table.
        floatfmt : str, default ".6g"
            Format of the floats.
        max_rows : int or None, default MAX_ROWS
            Rows shown; None shows all.
        """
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
        """Add an image link.

        Parameters
        ----------
        caption : str
            The alt text.
        filename : str
            The image file, relative to the report.
        """
        self.lines += [f"![{caption}]({filename})", ""]

    def render(self) -> str:
        """The whole report.

        Returns
        -------
        str
            The title heading and every line, ending in one newline.
        """
        return "\n".join([f"# {self.title}", ""] + self.lines).rstrip() + "\n"


__all__ = ["Summary", "MAX_ROWS"]
