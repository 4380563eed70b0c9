"""One BLAS thread while the seed 002 filters run (small matrices, a shared machine).

The UKF's covariance products are (83 x 167) @ (167 x 83): OpenBLAS spreads them over
every core, and on a machine whose cores are busy the threads wait for each other
(measured: a 1-day UKF at L = 83 took 3.9 s with the default threads and 1.0 s with
one). :func:`single_blas_thread` sets every OpenBLAS loaded in this process (numpy's,
scipy's) to one thread for the duration of a ``with`` block and restores the count
afterwards; without an OpenBLAS it does nothing.
"""

from __future__ import annotations

import contextlib
import ctypes

_PREFIXES = ("scipy_openblas", "openblas")
_SUFFIXES = ("64_", "")


def _openblas_libraries() -> list:
    """(set, get) function pairs of the OpenBLAS libraries mapped into this process."""
    try:
        with open("/proc/self/maps") as fh:
            paths = sorted({ln.split()[-1] for ln in fh if "openblas" in ln.lower()})
    except OSError:
        return []
    out = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for pre in _PREFIXES:
            for suf in _SUFFIXES:
                set_f = getattr(lib, f"{pre}_set_num_threads{suf}", None)
                get_f = getattr(lib, f"{pre}_get_num_threads{suf}", None)
                if set_f is not None and get_f is not None:
                    out.append((set_f, get_f))
                    break
            else:
                continue
            break
    return out


@contextlib.contextmanager
def single_blas_thread():
    """Run the block with one OpenBLAS thread, then restore the previous counts.

    Yields
    ------
    int
        The number of OpenBLAS libraries limited (0: none found).
    """
    libs = _openblas_libraries()
    before = [int(get()) for _, get in libs]
    for set_f, _ in libs:
        set_f(1)
    try:
        yield len(libs)
    finally:
        for (set_f, _), n in zip(libs, before, strict=True):
            set_f(n)


__all__ = ["single_blas_thread"]
