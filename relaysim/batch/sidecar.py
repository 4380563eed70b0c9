"""The sweep's settings sidecar (``sweep.json``) and the check of a resume against it.

``sweep.json`` beside the CSV journal (:mod:`relaysim.batch.journal`) records the
settings the rows were computed with (a :func:`sweep_fingerprint`), written atomically
before the first row; ``--resume`` compares it with the settings of the new command and
refuses a journal made with other settings, or one without a sidecar (an older relaysim).

The functions here return problems (one message per problem) rather than raise, so that
:mod:`relaysim.batch.sweep` turns them into one ``SweepError``.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path

from relaysim.batch.journal import _atomic_write

SIDECAR_FORMAT = "relaysim-sweep/1"

FINGERPRINT_LABELS = {
    "scenario_sha256": "the scenario file's content (sha256)",
    "sets": "--set",
    "seed": "--seed",
    "samples": "--samples",
    "vary_keys": "the --vary keys",
}
"""What each fingerprint field is, as the user typed it (for the mismatch message)."""


def sweep_fingerprint(
    scenario_bytes: bytes,
    sets: Iterable[str],
    seed: int | None,
    samples: int | None,
    vary_keys: Iterable[str],
) -> dict[str, object]:
    """The settings a sweep's rows depend on, beyond each point's own overrides.

    The scenario file's bytes (as a sha256 hex digest), the ``--set`` strings in order,
    the base ``--seed`` and ``--samples`` (None when not given) and the varied keys in
    order. The varied values are not in it: each row's point id already encodes them, and
    a resume may add values to a key (a larger grid).

    Parameters
    ----------
    scenario_bytes : bytes
        The scenario file's contents.
    sets : iterable of str
        The ``--set`` strings, in order.
    seed : int or None
        The base ``--seed``.
    samples : int or None
        ``--samples``.
    vary_keys : iterable of str
        The varied key paths, in order.

    Returns
    -------
    dict of str to object
        The fields of :data:`FINGERPRINT_LABELS`, JSON-serialisable.
    """
    return {
        "scenario_sha256": hashlib.sha256(scenario_bytes).hexdigest(),
        "sets": list(sets),
        "seed": seed,
        "samples": samples,
        "vary_keys": list(vary_keys),
    }


def sidecar_path(csv_path: str | os.PathLike) -> Path:
    """The settings sidecar of a sweep CSV: ``sweep.csv`` -> ``sweep.json``.

    Parameters
    ----------
    csv_path : str or os.PathLike
        The sweep CSV.

    Returns
    -------
    pathlib.Path
        The same path with suffix ``.json``.
    """
    return Path(csv_path).with_suffix(".json")


def write_sidecar(csv_path: str | os.PathLike, fingerprint: Mapping[str, object]) -> Path:
    """Write the sidecar of ``csv_path`` atomically; returns its path.

    Parameters
    ----------
    csv_path : str or os.PathLike
        The sweep CSV.
    fingerprint : mapping of str to object
        From :func:`sweep_fingerprint`.

    Returns
    -------
    pathlib.Path
        The sidecar (:func:`sidecar_path`).
    """
    path = sidecar_path(csv_path)
    doc = {"format": SIDECAR_FORMAT, "csv": Path(csv_path).name, "fingerprint": fingerprint}
    _atomic_write(path, json.dumps(doc, indent=1, sort_keys=True) + "\n")
    return path


def _show(value: object) -> str:
    if isinstance(value, str) and len(value) == 64:
        return value[:12] + "..."  # a digest: enough to tell two apart
    return "none" if value is None else json.dumps(value)


def resume_problems(csv_path: str | os.PathLike, fingerprint: Mapping[str, object]) -> list[str]:
    """Why the journal at ``csv_path`` cannot be resumed with ``fingerprint`` (empty: it can).

    No CSV: nothing to resume, no problem. A CSV without a readable sidecar, or a sidecar
    whose fingerprint differs: one message per differing field, naming it and both values.

    Parameters
    ----------
    csv_path : str or os.PathLike
        The sweep CSV.
    fingerprint : mapping of str to object
        The new command's :func:`sweep_fingerprint`.

    Returns
    -------
    list of str
        One message per problem, each naming the sidecar.
    """
    csv_path = Path(csv_path)
    side = sidecar_path(csv_path)
    advice = "use another --out, or drop --resume to start over"
    if not csv_path.exists():
        return []
    try:
        doc = json.loads(side.read_text(encoding="utf-8"))
        old = doc["fingerprint"]
        if doc.get("format") != SIDECAR_FORMAT or not isinstance(old, dict):
            raise ValueError(f"not a {SIDECAR_FORMAT} file")
    except FileNotFoundError:
        return [
            f"{side}: --resume: {csv_path.name} has no settings record {side.name} (made "
            f"by an older relaysim?), so its rows cannot be checked against this "
            f"command's settings; {advice}"
        ]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        return [f"{side}: --resume: cannot read the settings record ({exc}); {advice}"]
    new = json.loads(json.dumps(dict(fingerprint)))  # tuples -> lists, as stored
    problems = []
    for key in dict.fromkeys([*new, *old]):
        if old.get(key) != new.get(key):
            label = FINGERPRINT_LABELS.get(key, key)
            problems.append(
                f"{side}: --resume: {label} differs from the journal's (journal: "
                f"{_show(old.get(key))}, now: {_show(new.get(key))}); {advice}"
            )
    return problems


__all__ = [
    "resume_problems",
    "sidecar_path",
    "sweep_fingerprint",
    "write_sidecar",
]
