"""Output directories: checked before any work, replaced only when relaysim wrote them.

Every command that writes (``run``, ``sweep``, ``reproduce``, ``bench``) calls
:func:`check_output_dir` before it computes anything, so that a bad ``--out`` is an
input error (exit 2) and not a traceback after the whole simulation.
"""

from __future__ import annotations

import os
from pathlib import Path


class OutputDirError(Exception):
    """An output directory that cannot or may not be written; ``problems`` as for
    :class:`~relaysim.scenario.load.ScenarioError` (one message per problem)."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


def check_output_dir(path: str | os.PathLike, option: str = "--out") -> Path:
    """Check that ``path`` can be created or replaced as an output directory.

    Raises :class:`OutputDirError` naming ``option`` when ``path`` (or one of its
    parents) is a file, or the nearest existing ancestor is not writable. Returns the
    path. Nothing is created.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise OutputDirError([f"{option}: {out} exists and is not a directory"])
    anc = out
    while not anc.exists():
        if anc.parent == anc:
            break
        anc = anc.parent
    if anc.exists() and not anc.is_dir():
        raise OutputDirError([f"{option}: {out}: {anc} is a file, not a directory"])
    probe = anc if anc.exists() else Path(".")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputDirError([f"{option}: {out}: {probe} is not writable"])
    return out


__all__ = ["OutputDirError", "check_output_dir"]
