"""CCSDS exports through ``ccsds-ndm``: the epochs, formats and file I/O they share.

The OEM (orbiter ephemerides) is :mod:`relaysim.output.ccsds_oem`'s, the TDM (two-way
ranges) :mod:`relaysim.output.ccsds_tdm`'s.

Times: simulation time t_s (float seconds) is mapped to calendar epochs as
``epoch + t_s`` with ``epoch`` the calendar instant of t_s = 0 (default
2026-01-01T00:00:00) in ``time_system`` (default TDB). Epochs are written with 9
decimals (nanoseconds), so times round-trip to <= 0.5 ns plus float64 rounding of t_s.
No leap seconds are applied (exact for TDB/TT/TAI; for UTC the span must not cross one).

Formats: "kvn" (default) or "xml", both written and read by ccsds-ndm (ndmxml 4 models).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path

import numpy as np
from ccsds_ndm.mapping import NDMFileFormats
from ccsds_ndm.ndm_io import NdmIo

from relaysim.physics.registry import lookup

DEFAULT_EPOCH = "2026-01-01T00:00:00"
FORMATS = {"kvn": NDMFileFormats.KVN, "xml": NDMFileFormats.XML}
TIME_SYSTEMS = ("TDB", "TT", "TAI", "UTC", "GPS", "TCB", "TCG", "UT1", "MET", "MRT", "SCLK")


# ------------------------------------------------------------------------- epochs


def _epoch_ns(epoch: str | np.datetime64) -> np.datetime64:
    """Calendar epoch -> numpy datetime64[ns]; accepts YYYY-MM-DDThh:mm:ss[.f][Z] and
    YYYY-DDDThh:mm:ss[.f]."""
    text = str(epoch).strip().rstrip("Z")
    m = re.match(r"^(-?\d{4})-(\d{3})T(.*)$", text)
    if m:  # day-of-year form
        day0 = np.datetime64(f"{m.group(1)}-01-01", "D") + (int(m.group(2)) - 1)
        text = f"{day0}T{m.group(3)}"
    try:
        return np.datetime64(text, "ns")
    except ValueError as exc:
        raise ValueError(f"epoch {epoch!r} is not an ISO date-time: {exc}") from None


def epoch_strings(t_s: np.ndarray, epoch: str | np.datetime64 = DEFAULT_EPOCH) -> list[str]:
    """Times (N,) [s since epoch] -> CCSDS epoch strings with nanoseconds.

    Parameters
    ----------
    t_s : numpy.ndarray
        (N,) times since ``epoch`` [s], rounded to whole nanoseconds.
    epoch : str or numpy.datetime64, default DEFAULT_EPOCH
        Calendar instant of t = 0 (YYYY-MM-DDThh:mm:ss[.f][Z] or YYYY-DDDThh:mm:ss[.f]).

    Returns
    -------
    list of str
        N ISO strings with 9 decimals.

    Raises
    ------
    ValueError
        If ``epoch`` is not an ISO date-time.
    """
    ns = np.rint(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64)
    stamps = _epoch_ns(epoch) + ns.astype("timedelta64[ns]")
    return list(np.datetime_as_string(stamps, unit="ns"))


def seconds_since(stamps: Iterable[str], epoch: str | np.datetime64 = DEFAULT_EPOCH):
    """CCSDS epoch strings -> (N,) float seconds since ``epoch``.

    Parameters
    ----------
    stamps : iterable of str
        Epochs, in either form :func:`epoch_strings` accepts for ``epoch``.
    epoch : str or numpy.datetime64, default DEFAULT_EPOCH
        Calendar instant of t = 0.

    Returns
    -------
    numpy.ndarray
        (N,) seconds since ``epoch`` [s], from exact nanoseconds with one rounding.

    Raises
    ------
    ValueError
        If a stamp or ``epoch`` is not an ISO date-time.
    """
    e = _epoch_ns(epoch)
    ns = np.array([(_epoch_ns(s) - e).astype(np.int64) for s in stamps], dtype=np.int64)
    whole, frac = np.divmod(ns, 1_000_000_000)  # exact split, then one rounding
    return whole.astype(float) + frac.astype(float) * 1e-9


# ---------------------------------------------------------------------------- I/O


def _format(fmt: str) -> NDMFileFormats:
    return lookup(FORMATS, fmt, "CCSDS format")


def _check_time_system(time_system: str) -> None:
    lookup(dict.fromkeys(TIME_SYSTEMS), time_system, "TIME_SYSTEM")


def _emit(dest, text: str) -> None:
    if hasattr(dest, "write"):
        dest.write(text)
    else:
        Path(dest).write_text(text, encoding="utf-8")


def _load(src):
    text = src.read() if hasattr(src, "read") else Path(src).read_text(encoding="utf-8")
    if isinstance(text, bytes):
        text = text.decode()
    return NdmIo().from_string(text)


__all__ = [
    "DEFAULT_EPOCH",
    "FORMATS",
    "TIME_SYSTEMS",
    "epoch_strings",
    "seconds_since",
]
