"""Sweep specs: the ``--vary`` grammar, the grid of points, their validation, the errors.

``parse_vary(["traffic.data_rate_kbps=10,20", "body.density_g_cm3=2:4:3"])`` parses the
``--vary`` specs (values parsed as by ``--set``: TOML scalars or arrays, bare words as
strings; ``start:stop:num`` is a linspace); ``grid_points(vary, samples, base_seed)`` is
their Cartesian product in a fixed order (first key outermost, Monte Carlo seeds
innermost), each point with a stable id.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from relaysim.batch.journal import FIXED_COLUMNS, format_value, point_id
from relaysim.scenario.overrides import parse_value

_KEY_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*(\.([A-Za-z_][A-Za-z0-9_-]*|\d+))*$")
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_LINSPACE_RE = re.compile(rf"^\s*({_NUM})\s*:\s*({_NUM})\s*:\s*(\d+)\s*$")


class SweepError(ValueError):
    """Bad sweep input (exit status 2).

    Parameters
    ----------
    errors : list of str
        One message per problem; kept as ``errors``, joined by "; " as the text.
    """

    def __init__(self, errors: list[str]):
        self.errors = list(errors)
        super().__init__("; ".join(self.errors))


class SweepSpecError(SweepError):
    """A bad ``--vary`` spec; its one error is ``--vary <key>: <message>``.

    Parameters
    ----------
    key : str
        The key path (or the raw spec if it has no key).
    message : str
        What is wrong with it.
    """

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__([f"--vary {key}: {message}"])


@dataclass(frozen=True)
class SweepPoint:
    """One sweep point.

    Parameters
    ----------
    index : int
        Position in grid order (0-based).
    point_id : str
        Stable 12-hex id of the overrides and seed (:func:`~relaysim.batch.journal.point_id`).
    overrides : dict of str to object
        Key path -> value.
    seed : int or None
        The point's seed; None keeps the scenario's.
    """

    index: int
    point_id: str
    overrides: dict[str, object]
    seed: int | None


def _split_top_level(text: str) -> list[str]:
    """Split on commas outside brackets and quotes: ``[1,2],[3,4]`` -> 2 items."""
    items, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            items.append(text[start:i])
            start = i + 1
    items.append(text[start:])
    return items


def parse_vary(specs: list[str]) -> dict[str, list[object]]:
    """Parse ``key.path=v1,v2,...`` specs into {key path: [values]} (spec order kept).

    An item ``start:stop:num`` expands to ``numpy.linspace(start, stop, num)`` floats;
    any other item is parsed as by ``--set``.

    Parameters
    ----------
    specs : list of str
        The ``--vary`` strings.

    Returns
    -------
    dict of str to list
        Key path -> its values, in spec order.

    Raises
    ------
    SweepSpecError
        Naming the key, for: no '=', a malformed key path, an empty value list or item,
        num < 1, a duplicate value, a key given twice, a fixed column (``seed``).
    """
    vary: dict[str, list[object]] = {}
    for spec in specs:
        if "=" not in spec:
            raise SweepSpecError(spec, "expected key.path=v1,v2,... (no '=' sign)")
        key, _, text = spec.partition("=")
        key = key.strip()
        if not _KEY_RE.match(key):
            raise SweepSpecError(key or spec, "malformed key path (want e.g. traffic.alpha)")
        if key in vary:
            raise SweepSpecError(key, "key given twice; put all its values in one --vary")
        if key in FIXED_COLUMNS:
            raise SweepSpecError(key, "is a column of every sweep; for seeds give --samples N")
        if not text.strip():
            raise SweepSpecError(key, "empty value list")
        values: list[object] = []
        for item in _split_top_level(text):
            if not item.strip():
                raise SweepSpecError(key, f"empty value in {text!r}")
            m = _LINSPACE_RE.match(item)
            if m:
                num = int(m.group(3))
                if num < 1:
                    raise SweepSpecError(key, f"linspace {item.strip()!r} needs num >= 1")
                grid = np.linspace(float(m.group(1)), float(m.group(2)), num)
                values.extend(float(v) for v in grid)
            else:
                values.append(parse_value(item.strip()))
        seen: set[str] = set()
        for v in values:
            numeric = isinstance(v, int | float) and not isinstance(v, bool)
            token = f"num:{float(v)!r}" if numeric else f"{type(v).__name__}:{format_value(v)}"
            if token in seen:
                raise SweepSpecError(key, f"duplicate value {format_value(v)}")
            seen.add(token)
        vary[key] = values
    return vary


def grid_points(
    vary: Mapping[str, list[object]], samples: int | None = None, base_seed: int | None = None
) -> list[SweepPoint]:
    """Cartesian product of ``vary`` (first key outermost), times ``samples`` Monte Carlo
    seeds ``base_seed + k`` (k = 0..samples-1, innermost).

    Parameters
    ----------
    vary : mapping of str to list
        Key path -> values, as from :func:`parse_vary`.
    samples : int, optional
        Seeds per grid point (>= 1). Without it every point has seed ``base_seed``.
    base_seed : int, optional
        First seed; with ``samples`` None counts as 0, without it None keeps the
        scenario's own seed.

    Returns
    -------
    list of SweepPoint
        In grid order, ``index`` 0, 1, ...

    Raises
    ------
    SweepError
        If ``samples`` < 1.
    """
    if samples is not None and samples < 1:
        raise SweepError([f"--samples: must be >= 1, got {samples}"])
    keys = list(vary)
    if samples is None:
        seeds: list[int | None] = [base_seed]
    else:
        seeds = [(base_seed or 0) + k for k in range(samples)]
    points = []
    for combo in itertools.product(*(vary[k] for k in keys)):
        overrides = dict(zip(keys, combo, strict=True))
        for seed in seeds:
            points.append(SweepPoint(len(points), point_id(overrides, seed), overrides, seed))
    return points


def validate_points(
    points: list[SweepPoint], validate_point: Callable[[dict[str, object]], list[str]]
) -> list[str]:
    """All distinct errors ``validate_point(overrides)`` reports over ``points``.

    Parameters
    ----------
    points : list of SweepPoint
        The grid; each distinct override set is checked once (seeds are not).
    validate_point : callable
        ``validate_point(overrides) -> list of str`` (empty: the point loads).

    Returns
    -------
    list of str
        The errors in grid order, each once.
    """
    errors: list[str] = []
    checked: set[str] = set()
    for p in points:
        pid = point_id(p.overrides, None)
        if pid in checked:
            continue
        checked.add(pid)
        for e in validate_point(dict(p.overrides)):
            if e not in errors:
                errors.append(e)
    return errors
