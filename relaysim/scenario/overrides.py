"""``--set key.path=value`` overrides applied to the raw TOML mapping before validation.

A path is dotted: ``traffic.data_rate_kbps``, ``body.semi_axes_km``, and ``orbiters.0.name``
for an entry of an array of tables. Values are parsed as TOML (``20``, ``"inf"``, ``[1, 2, 3]``,
``true``); anything that is not valid TOML is taken as a string.
"""

from __future__ import annotations

import tomllib
from typing import Any


def parse_value(text: str) -> Any:
    """A TOML value from text; bare words that are not TOML become strings.

    Parameters
    ----------
    text : str
        ``20``, ``"inf"``, ``[1, 2, 3]``, ``true``, ``fluid``, ...

    Returns
    -------
    Any
        The TOML value, or ``text`` itself if it is not valid TOML.
    """
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def set_path(raw: dict, path: str, value: Any) -> str | None:
    """Set ``raw[path] = value`` creating tables as needed; returns an error message or None.

    Parameters
    ----------
    raw : dict
        The raw TOML mapping, changed in place.
    path : str
        Dotted key path; a number indexes an existing entry of an array of tables.
    value : Any
        The new value.

    Returns
    -------
    str or None
        Why the path cannot be set (empty, no such entry, not a table), or None.
    """
    parts = path.split(".")
    if not path or any(p == "" for p in parts):
        return "empty key path"
    node: Any = raw
    for i, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                return f"{'.'.join(parts[: i + 1])}: no entry {part!r} (have {len(node)})"
            node = node[int(part)]
        elif isinstance(node, dict):
            node = node.setdefault(part, {})
        else:
            return f"{'.'.join(parts[:i])} is not a table"
    last = parts[-1]
    if isinstance(node, list):
        if not last.isdigit() or int(last) >= len(node):
            return f"no entry {last!r} (have {len(node)})"
        node[int(last)] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        return f"{'.'.join(parts[:-1])} is not a table"
    return None


def apply_overrides(raw: dict, sets: list[str]) -> list[tuple[str, str]]:
    """Apply ``key.path=value`` strings to ``raw`` in place; returns (key, message) problems.

    Parameters
    ----------
    raw : dict
        The raw TOML mapping, changed in place.
    sets : list of str
        ``key.path=value`` strings, applied in order; values as by :func:`parse_value`.

    Returns
    -------
    list of tuple[str, str]
        (key path, or the whole string if it has no '=', message) per problem.
    """
    problems = []
    for item in sets:
        if "=" not in item:
            problems.append((item, "an override must look like key.path=value"))
            continue
        path, text = item.split("=", 1)
        path = path.strip()
        err = set_path(raw, path, parse_value(text.strip()))
        if err:
            problems.append((path, err))
    return problems


__all__ = ["parse_value", "set_path", "apply_overrides"]
