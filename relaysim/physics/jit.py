"""Optional compiled kernels (numba, the ``fast`` extra) and where their code is cached.

A kernel is plain Python over numpy arrays, written so that numba can compile it; without
numba the caller uses its own numpy path (the same results, slower). The compiled code
is cached in the kernel's package ``__pycache__`` (numba's in-tree cache, beside where
Python keeps the module's bytecode) when that directory is writable, or in
``NUMBA_CACHE_DIR`` if the user set it; never in the user's home (numba's fallback) or
beside a scenario. A later process loads it in milliseconds. A run's own files still go
only into its output directory.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path


def may_cache(module_file: str) -> bool:
    """Whether numba may cache a kernel defined in ``module_file``: NUMBA_CACHE_DIR is set,
    or the module's ``__pycache__`` (or, before it exists, its directory) is writable, so
    that numba's in-tree cache is taken, not its fallback in the user's home.

    Parameters
    ----------
    module_file : str
        The kernel module's ``__file__``.

    Returns
    -------
    bool
        True if caching stays in the package (or where the user said).
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return True
    here = Path(module_file).resolve().parent
    target = here / "__pycache__"
    return os.access(target if target.is_dir() else here, os.W_OK | os.X_OK)


def compile_or_none(fn, module_file: str):
    """``fn`` compiled by numba (nogil, cached per :func:`may_cache`), or None without numba.

    Parameters
    ----------
    fn : callable
        A module-level kernel.
    module_file : str
        Its module's ``__file__``.

    Returns
    -------
    callable or None
        The compiled kernel (compiled, or loaded from the cache, at its first call).
    """
    try:
        import numba
    except ImportError:
        return None
    return numba.njit(nogil=True, cache=may_cache(module_file))(fn)


def numba_available() -> bool:
    """Whether numba is installed (without importing it).

    Returns
    -------
    bool
        True if :func:`compile_or_none` will compile.
    """
    return importlib.util.find_spec("numba") is not None


__all__ = ["compile_or_none", "may_cache", "numba_available"]
