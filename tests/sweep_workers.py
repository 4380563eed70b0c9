"""Importable (picklable) sweep workers for tests/test_sweep.py.

``figures`` is a closed-form function of the overrides and the seed, so every executor
(in-process, process pool, Dask) must give the same CSV bit for bit.
"""

from __future__ import annotations

import math
import os
import time


def figures(overrides: dict, seed: int | None) -> dict:
    """Headline figures of a fake scenario: raises for x == 3 (a failing point)."""
    x = float(overrides.get("x", 0.0))
    if x == 3.0:
        raise ValueError(f"x = {x} is not allowed\nsecond line of the message")
    mode = overrides.get("mode", "a")
    s = 0 if seed is None else seed
    out = {"y": x * x + s, "sqrt_x": math.sqrt(abs(x)), "label": f"{mode}-{x:g}"}
    if mode == "b":
        out["only_b"] = 1.0 / 3.0 + x
    return out


def slow_figures(overrides: dict, seed: int | None) -> dict:
    """:func:`figures` after a pause (for the kill-and-resume test); the pause is
    SWEEP_TEST_SLEEP_S seconds (default 0.1)."""
    time.sleep(float(os.environ.get("SWEEP_TEST_SLEEP_S", "0.1")))
    return figures(overrides, seed)


def not_a_dict(overrides: dict, seed: int | None):
    return [1, 2, 3]


def crash(overrides: dict, seed: int | None) -> dict:
    """Kill the worker process itself for x == 2 (the pool breaks)."""
    if float(overrides.get("x", 0.0)) == 2.0:
        os._exit(3)
    return figures(overrides, seed)
