"""Replacing a run's output directory: staged beside it, renamed in, cleaned up after a kill.

A run's directory is replaced, never deleted first (:func:`install`): the new result is
written into a staging directory ``.<name>.partial-<pid>-<rand>`` beside it
(:func:`new_staging`), the old directory is renamed aside to ``.<name>.old-<pid>-<rand>``,
the new one renamed in, and only then the old one removed. A kill at any point leaves the
old or the new complete result; :func:`clean_stale` (run at the start of every write into
the same parent) removes the staging directories of dead processes and puts an aside
directory back when its output is missing. Only a relaysim output is replaced or put
back (:func:`~relaysim.runner.outdir.replace_problems`).
"""

from __future__ import annotations

import os
import re
import secrets
import shutil
from pathlib import Path

from .outdir import OutputDirError, replace_problems

_STALE = re.compile(r"^\.(?P<name>.+)\.(?P<kind>partial|old)-(?P<pid>\d+)-[0-9a-z_]+$")


def new_staging(out: Path) -> Path:
    """A fresh staging directory ``.<name>.partial-<pid>-<rand>`` beside ``out``.

    Mode 0777 less the umask, as a plain ``mkdir``: the result keeps the usual permissions.

    Parameters
    ----------
    out : pathlib.Path
        The output directory the staging directory will be installed as.

    Returns
    -------
    pathlib.Path
        The new, empty directory.
    """
    while True:
        stage = out.parent / f".{out.name}.partial-{os.getpid()}-{secrets.token_hex(4)}"
        try:
            stage.mkdir()
            return stage
        except FileExistsError:
            continue


def install(stage: Path, out: Path, option: str = "out_dir") -> None:
    """Rename the complete directory ``stage`` to ``out``, replacing a relaysim output.

    Order: old -> ``.<name>.old-<pid>-<rand>``, stage -> out, remove the old; if the
    second rename fails the old one is renamed back.

    Parameters
    ----------
    stage : pathlib.Path
        The complete new output (from :func:`new_staging`).
    out : pathlib.Path
        Where it goes.
    option : str, default "out_dir"
        The option or key that gave ``out``, named in the messages.

    Raises
    ------
    OutputDirError
        If ``out`` is not replaceable (checked again here, after the work).
    """
    if not os.path.lexists(out):
        os.replace(stage, out)
        return
    if out.is_symlink() or not out.is_dir():
        raise OutputDirError([f"{option}: {out}: exists and is not a directory"])
    problems = replace_problems(out)
    if problems:
        raise OutputDirError([f"{option}: {out}: {p}" for p in problems])
    aside = out.parent / f".{out.name}.old-{os.getpid()}-{secrets.token_hex(4)}"
    os.replace(out, aside)
    try:
        os.replace(stage, out)
    except BaseException:
        try:
            os.replace(aside, out)
        except OSError:  # left for clean_stale of the next write
            pass
        raise
    shutil.rmtree(aside, ignore_errors=True)


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists (signal 0); unknown counts as alive."""
    if pid <= 0:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def clean_stale(parent: Path) -> list[str]:
    """Remove what killed writers left in ``parent``; returns what was done.

    Only directories named ``.<name>.partial-<pid>-<rand>`` or ``.<name>.old-<pid>-<rand>``
    whose process is dead: a staging directory is removed; an aside directory is renamed
    back to ``<name>`` when that is missing, else removed (both only if it is a relaysim
    output). Errors are ignored: cleaning is best effort.

    Parameters
    ----------
    parent : pathlib.Path
        The directory that holds the outputs.

    Returns
    -------
    list of str
        One line per directory removed or restored.
    """
    done = []
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return done
    for entry in entries:
        m = _STALE.match(entry.name)
        if not m or not entry.is_dir(follow_symlinks=False):
            continue
        pid = int(m["pid"])
        if pid == os.getpid() or pid_alive(pid):
            continue
        path = Path(entry.path)
        try:
            if m["kind"] == "partial":
                shutil.rmtree(path)
                done.append(f"removed {path}")
            elif replace_problems(path) == []:
                target = parent / m["name"]
                if not os.path.lexists(target):
                    os.replace(path, target)
                    done.append(f"restored {target} from {path}")
                else:
                    shutil.rmtree(path)
                    done.append(f"removed {path}")
        except OSError:
            continue
    return done


__all__ = [
    "new_staging",
    "install",
    "clean_stale",
]
