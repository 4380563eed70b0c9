"""Output directories: checked before any work, replaced only when relaysim wrote them.

Every command that writes (``run``, ``sweep``, ``reproduce``, ``bench``) calls
:func:`check_output_dir` before it computes anything, so that a bad ``--out`` is an
input error (exit 2) and not a traceback after the whole simulation.

An existing directory is replaced only if it is a relaysim output
(:func:`replace_problems`): a ``run.json`` written by relaysim and nothing beyond the
files it lists. How it is replaced (a staging directory renamed in, and the clean-up
after a kill) is :mod:`relaysim.runner.staging`'s.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path

from ..scenario.names import scenario_name_problem

MARKER = "relaysim_output"
"""The ``run.json`` key that says relaysim wrote the directory (value: manifest version)."""

LEGACY_KEYS = frozenset({"scenario", "source", "files"})
"""The keys of a ``run.json`` written by relaysim before the marker existed."""

PSEUDO_FILESYSTEMS = frozenset(
    {"proc", "sysfs", "devtmpfs", "devpts", "cgroup", "cgroup2", "debugfs", "tracefs",
     "securityfs", "configfs", "pstore", "bpf", "mqueue", "fusectl", "hugetlbfs"}
)  # fmt: skip
"""Filesystem types that hold no files of ours (``/proc``, ``/sys``, ``/dev``)."""


class OutputDirError(Exception):
    """An output directory that cannot or may not be written.

    Parameters
    ----------
    problems : list of str
        One message per problem, as for :class:`~relaysim.scenario.load.ScenarioError`;
        kept as ``problems``, joined by newlines as the exception's text.
    """

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))

    def __reduce__(self):  # picklable from worker processes (reproduce)
        return (type(self), (self.problems,))


class OutputWriteError(OutputDirError):
    """Writing failed after the work (disk full, permissions changed).

    The staging directory is removed and the previous output, if any, is untouched.

    Parameters
    ----------
    problems : list of str
        One message per problem.
    """


def default_out_dir(
    name: str, overrides: Sequence[str] = (), base: str = "reports", source: str | None = None
) -> Path:
    """``base/<name>/``, or ``base/<name>-<8 hex>/`` when there are overrides.

    ``overrides`` are the ``key.path=value`` strings of ``--set`` (and ``seed=N`` of
    ``--seed``), in order; the suffix is the start of the sha256 of them, so a run with
    overrides never replaces the plain run's directory. ``name`` must be one safe path
    component (no separator, no ``..``, no leading dot).

    Parameters
    ----------
    name : str
        The scenario's name.
    overrides : sequence of str, default ()
        The ``--set`` strings, then ``seed=N``, in order.
    base : str, default "reports"
        The parent directory.
    source : str, optional
        The scenario file, named in the error message.

    Returns
    -------
    pathlib.Path
        The directory (not created, not checked).

    Raises
    ------
    OutputDirError
        If ``name`` is not a safe path component.
    """
    problem = scenario_name_problem(name)
    if problem is not None:
        where = f"{source}: " if source else ""
        raise OutputDirError(
            [
                f"{where}name: {name!r} {problem}; it names the output directory: "
                "rename it or give --out"
            ]
        )
    if not overrides:
        return Path(base) / name
    digest = hashlib.sha256("\n".join(overrides).encode()).hexdigest()[:8]
    return Path(base) / f"{name}-{digest}"


def check_output_dir(
    path: str | os.PathLike,
    option: str = "--out",
    *,
    replace: bool = False,
    protect: Iterable[str | os.PathLike] = (),
) -> Path:
    """Check that ``path`` can be created (or written into) as an output directory.

    Nothing is left behind: the probe directory is removed again.

    Parameters
    ----------
    path : str or os.PathLike
        The output directory.
    option : str, default "--out"
        The option or key that gave it, named in the messages.
    replace : bool, default False
        The directory is a run's, replaced as a whole: also refuse the places below.
    protect : iterable of str or os.PathLike, default ()
        Paths (the scenario file) that a replaced directory must not contain.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OutputDirError
        Naming ``option``, when ``path`` or one of its parents is a file, or a probe
        directory cannot be created and removed in the nearest existing ancestor
        (unwritable, read-only, ``/proc``, ``/sys``), or that ancestor is on a
        pseudo-filesystem. With ``replace`` also when ``path`` is ``/``, the home or the
        current directory, a symbolic link, an ancestor of a ``protect`` path, or an
        existing directory that is not a relaysim output (:func:`replace_problems`).
    """
    out = Path(path)
    label = f"{option}: {out}"
    if out.is_symlink() and replace:
        raise OutputDirError([f"{label}: is a symbolic link; give the directory it points to"])
    if out.exists() and not out.is_dir():
        raise OutputDirError([f"{label}: exists and is not a directory"])
    anc = Path(os.path.abspath(out))
    while not anc.exists() and anc.parent != anc:
        anc = anc.parent
    if not anc.is_dir():
        raise OutputDirError([f"{label}: {anc} is a file, not a directory"])
    if replace:
        _refuse_special(out, label, protect)
        if out.exists():
            problems = replace_problems(out)
            if problems:
                raise OutputDirError([f"{label}: {p}" for p in problems])
        anc = Path(os.path.abspath(out)).parent
        while not anc.exists() and anc.parent != anc:
            anc = anc.parent
    fs = filesystem_type(anc)
    if fs in PSEUDO_FILESYSTEMS:
        raise OutputDirError([f"{label}: {anc} is on a {fs} pseudo-filesystem, not a disk"])
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".relaysim-probe-", dir=anc))
    except OSError as exc:
        raise OutputDirError(
            [f"{label}: cannot create a directory in {anc}: {_why(exc)}"]
        ) from None
    return out


def _refuse_special(out: Path, label: str, protect: Iterable) -> None:
    real = Path(os.path.realpath(out))
    special = {Path(os.path.realpath(os.getcwd())): "the current directory"}
    try:
        special[Path(os.path.realpath(Path.home()))] = "the home directory"
    except RuntimeError:  # no home directory known
        pass
    if real == Path(real.anchor):
        special[real] = "the root directory"
    if real in special:
        raise OutputDirError([f"{label}: is {special[real]}; relaysim replaces its output dir"])
    for p in protect:
        if real in Path(os.path.realpath(p)).parents:
            raise OutputDirError([f"{label}: contains {p}; relaysim replaces its output dir"])


def filesystem_type(path: str | os.PathLike) -> str | None:
    """Type of the filesystem that holds ``path`` (Linux ``/proc/self/mounts``), or None.

    Parameters
    ----------
    path : str or os.PathLike
        Any path; symbolic links are resolved.

    Returns
    -------
    str or None
        The type of the longest mount point that contains ``path`` ("ext4", "proc", ...),
        or None when the mounts cannot be read.
    """
    real = os.path.realpath(path)
    try:
        with open("/proc/self/mounts") as fh:
            mounts = [line.split()[1:3] for line in fh if len(line.split()) > 2]
    except OSError:
        return None
    best, fs = "", None
    for mnt, kind in mounts:
        mnt = mnt.replace("\\040", " ")
        inside = real == mnt or real.startswith(mnt.rstrip("/") + "/")
        if inside and len(mnt) >= len(best):
            best, fs = mnt, kind
    return fs


def read_manifest(out: Path) -> dict | None:
    """The ``run.json`` of ``out`` if relaysim wrote it (marker or legacy keys), else None.

    Parameters
    ----------
    out : pathlib.Path
        An output directory.

    Returns
    -------
    dict or None
        The manifest (with a ``files`` list), or None if it is missing, unreadable, not a
        JSON object or not relaysim's.
    """
    try:
        data = json.loads((out / "run.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("files"), list):
        return None
    if data.get(MARKER) != 1 and set(data) != LEGACY_KEYS:
        return None
    return data


def replace_problems(out: Path) -> list[str]:
    """Why the existing directory ``out`` may not be replaced ([] if it may).

    It may when it is empty, or holds a relaysim ``run.json`` and no entry beyond the
    regular files that manifest lists (anything else is a user's file: never deleted).

    Parameters
    ----------
    out : pathlib.Path
        An existing directory.

    Returns
    -------
    list of str
        At most one message, without the directory's name.
    """
    try:
        entries = sorted(os.listdir(out))
    except OSError as exc:
        return [f"cannot list it: {_why(exc)}"]
    if not entries:
        return []
    manifest = read_manifest(out)
    if manifest is None:
        why = "its run.json was not written by relaysim" if "run.json" in entries else "no run.json"
        return [f"exists and is not a relaysim output ({why}); not replacing it"]
    listed = {str(f) for f in manifest["files"]} | {"run.json"}
    foreign = []
    for e in entries:
        p = out / e
        if e not in listed or p.is_symlink() or not p.is_file():
            foreign.append(e + ("/" if p.is_dir() and not p.is_symlink() else ""))
    if foreign:
        shown = ", ".join(foreign[:10]) + (
            f" and {len(foreign) - 10} more" if len(foreign) > 10 else ""
        )
        return [f"holds files relaysim did not write ({shown}); not replacing it"]
    return []


def _why(exc: OSError) -> str:
    return exc.strerror or str(exc)


__all__ = [
    "OutputDirError",
    "OutputWriteError",
    "check_output_dir",
    "default_out_dir",
    "replace_problems",
    "read_manifest",
    "filesystem_type",
    "MARKER",
]
