"""Check and convert the raw values of one scenario table against the key schema.

:func:`table` turns a raw TOML mapping into key -> converted value (defaults filled in,
None where a value is bad) and records one message per problem in a :class:`Problems`
list, each naming its key path. Used by :mod:`relaysim.scenario.load`.
"""

from __future__ import annotations

import collections
import difflib
import math
import reprlib
from typing import Any

from .keys import ARRAYS, REQUIRED, TABLES, Key, all_key_paths
from .names import NAME_RULES

_REPR = reprlib.Repr()  # keyword arguments need Python 3.12
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict, _REPR.maxlong = 2, 4, 4, 30
_REPR.maxstring = _REPR.maxother = 40


def show(value: Any) -> str:
    """A short repr of a user's value (bounded in length and depth).

    Parameters
    ----------
    value : Any
        Any value from a scenario file or override.

    Returns
    -------
    str
        Its ``reprlib`` repr: strings at most 40 characters, 4 items, 2 levels.
    """
    return _REPR.repr(value)


class Problems(list):
    """Problems of one source, each ``"<source>: <key.path>: <message>"`` (a list of str).

    Parameters
    ----------
    source : str
        The scenario file, the first part of every message.
    """

    def __init__(self, source: str):
        super().__init__()
        self.source = source

    def add(self, key: str, message: str) -> None:
        """Append ``"<source>: <key>: <message>"``.

        Parameters
        ----------
        key : str
            The dotted key path.
        message : str
            What is wrong with it.
        """
        self.append(f"{self.source}: {key}: {message}")


def _did_you_mean(key: str, where: str | None, valid: list[str]) -> str:
    near = difflib.get_close_matches(key, valid, n=1, cutoff=0.6)
    if near:
        return f" (did you mean {near[0]!r}?)"
    leaf = key.split(".")[-1]
    elsewhere = [p for p in all_key_paths() if p.split(".")[-1] == leaf]
    if elsewhere:
        return f" (did you mean {elsewhere[0]!r}?)"
    return ""


def _choice_problem(value: Any, key: Key) -> str | None:
    """Why ``value`` is not one of ``key.choices`` (with a "did you mean"), or None."""
    if not isinstance(value, str):
        return f"expected a string, got {show(value)}"
    if key.choices and value not in key.choices:
        near = difflib.get_close_matches(value, key.choices, n=1, cutoff=0.6)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        return f"unknown value {show(value)}{hint}; valid: {', '.join(key.choices)}"
    return None


def _names(path: str, key: Key, value: Any, problems: Problems) -> tuple[str, ...] | None:
    """A strs value: a list of distinct names of ``key.choices``, as a tuple."""
    if not isinstance(value, list):
        problems.add(
            path, f"expected a list of names ({', '.join(key.choices)}), got {show(value)}"
        )
        return None
    bad = [(i, why) for i, v in enumerate(value) if (why := _choice_problem(v, key))]
    for i, why in bad[:3]:  # a hostile list of a million gets three lines
        problems.add(f"{path}[{i}]", why)
    if bad:
        return None
    twice = sorted(v for v, n in collections.Counter(value).items() if n > 1)
    if twice:
        problems.add(path, f"lists {', '.join(map(repr, twice))} more than once")
        return None
    return tuple(value)


def _convert(path: str, key: Key, value: Any, problems: Problems) -> Any:
    kind = key.kind
    if kind == "strs":
        return _names(path, key, value, problems)
    if kind == "str":
        why = _choice_problem(value, key)
        if why:
            problems.add(path, why)
            return None
        why = NAME_RULES[key.rule][0](value) if key.rule else None
        if why:
            problems.add(path, f"{show(value)} {why}")
            return None
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            problems.add(path, f"expected true or false, got {show(value)}")
            return None
        return value
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            problems.add(path, f"expected an integer, got {show(value)}")
            return None
        return _check(path, key, value, problems)
    if kind.startswith("float") and kind != "float":
        n = int(kind[5:])
        if not isinstance(value, list) or len(value) != n:
            problems.add(path, f"expected a list of {n} numbers, got {show(value)}")
            return None
        out = [_scalar(f"{path}[{i}]", key, v, problems) for i, v in enumerate(value)]
        return None if any(v is None for v in out) else out
    return _scalar(path, key, value, problems)


def _scalar(path: str, key: Key, value: Any, problems: Problems) -> Any:
    if key.auto_ok and value == "auto":
        return "auto"
    if isinstance(value, str) and value.strip().lower() in ("inf", "+inf", "infinity"):
        value = math.inf
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = ' or "auto"' if key.auto_ok else (' or "inf"' if key.allow_inf else "")
        problems.add(path, f"expected a number{hint}, got {show(value)}")
        return None
    try:
        value = float(value)
    except OverflowError:  # an integer beyond the float range
        value = math.inf if value > 0 else -math.inf
    if math.isnan(value) or (math.isinf(value) and not key.allow_inf):
        problems.add(path, f"expected a finite number, got {show(value)}")
        return None
    return _check(path, key, value, problems)


def _check(path: str, key: Key, value: Any, problems: Problems) -> Any:
    why = key.check(value)
    if why:
        problems.add(path, why)
        return None
    return value


def table(
    raw: Any, spec: dict[str, Key], where: str, problems: Problems, required: bool = True
) -> dict[str, Any]:
    """Validate one table; returns key -> converted value (defaults filled, None if bad).

    Parameters
    ----------
    raw : Any
        The table from the TOML mapping (not a dict: a problem, read as empty).
    spec : dict of str to Key
        The table's keys.
    where : str
        The table's key path ("" for the top level), the prefix of every message's key.
    problems : Problems
        Gets one message per unknown key (with a "did you mean"), missing required key or
        bad value.
    required : bool, default True
        Report missing required keys (False: a table not in the file).

    Returns
    -------
    dict of str to Any
        Every key of ``spec`` -> its converted value, its default (``"inf"`` as inf), or
        None if it is bad or missing.
    """
    prefix = f"{where}." if where else ""
    if not isinstance(raw, dict):
        problems.add(where, f"expected a table, got {show(raw)}")
        raw = {}
    out: dict[str, Any] = {}
    for k in raw:
        if k not in spec and not (where == "" and (k in TABLES or k in ARRAYS)):
            valid = list(spec) + (list(TABLES) + list(ARRAYS) if where == "" else [])
            problems.add(prefix + k, "unknown key" + _did_you_mean(k, where, valid))
    for k, key in spec.items():
        if k in raw:
            out[k] = _convert(prefix + k, key, raw[k], problems)
        elif key.default is REQUIRED:
            if required:
                problems.add(prefix + k, "missing required key")
            out[k] = None
        else:
            out[k] = key.default if key.default != "inf" else math.inf
    return out


__all__ = ["Problems", "show", "table"]
