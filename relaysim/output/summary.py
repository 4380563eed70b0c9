"""summary.md: the run's tables in Markdown with its plots linked."""

from __future__ import annotations

from dataclasses import dataclass, field

import pandas as pd

from .tables import markdown


@dataclass
class Summary:
    """Sections of a Markdown report, written last so a complete file means a complete run."""

    title: str
    lines: list[str] = field(default_factory=list)

    def text(self, *paragraphs: str) -> None:
        for p in paragraphs:
            self.lines += [p, ""]

    def table(self, heading: str, df: pd.DataFrame, note: str = "", floatfmt: str = ".6g") -> None:
        self.lines += [f"## {heading}", ""]
        if note:
            self.lines += [note, ""]
        self.lines += [markdown(df, floatfmt), ""]

    def image(self, caption: str, filename: str) -> None:
        self.lines += [f"![{caption}]({filename})", ""]

    def render(self) -> str:
        return "\n".join([f"# {self.title}", ""] + self.lines).rstrip() + "\n"


__all__ = ["Summary"]
