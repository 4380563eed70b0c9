"""CCSDS TDM export of two-way ranges through ``ccsds-ndm``, and its reader.

TDM (``write_tdm``): one segment per (orbiter, probe) pair, PARTICIPANT_1 = orbiter,
PARTICIPANT_2 = probe, MODE = SEQUENTIAL, PATH = 1,2,1, TIMETAG_REF = RECEIVE,
RANGE_UNITS = km; one RANGE per exchange at its receive time t_rx_s. RANGE is the
record's measured_range_m (c (t_rx - t_tx - d) / 2, the one-way equivalent) in km. The
transmit time is not a TDM observable of a RANGE line, so it does not round-trip.

Times, formats and the file I/O are :mod:`relaysim.output.ccsds`'s.
"""

from __future__ import annotations

import io
import os
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
from ccsds_ndm.models.ndmxml4.ndmxml_4_0_0_master_4_0 import Tdm
from ccsds_ndm.models.ndmxml4.ndmxml_4_0_0_tdm_2_0 import (
    ModeType,
    RangeUnitsType,
    TdmBody,
    TdmData,
    TdmHeader,
    TdmMetadata,
    TdmSegment,
    TimetagRefType,
    TrackingDataObservationType,
)
from ccsds_ndm.ndm_io import NdmIo

from ..estimation.measurements import RangeRecord
from .ccsds import (
    DEFAULT_EPOCH,
    _check_time_system,
    _emit,
    _format,
    _load,
    epoch_strings,
    seconds_since,
)


@dataclass(frozen=True)
class RangeTrack:
    """One TDM segment read back.

    Parameters
    ----------
    orbiter, probe : str
        PARTICIPANT_1 and PARTICIPANT_2 ("" if absent).
    time_system, mode, path : str
        The segment's metadata ("" for an absent mode or path).
    t_rx_s : numpy.ndarray
        (N,) receive times, seconds since the reader's ``epoch`` [s].
    range_m : numpy.ndarray
        (N,) one-way-equivalent ranges [m].
    comments : list of str
        The metadata's COMMENT lines.
    """

    orbiter: str
    probe: str
    time_system: str
    mode: str
    path: str
    t_rx_s: np.ndarray
    range_m: np.ndarray
    comments: list[str] = field(default_factory=list)


def write_tdm(
    dest: io.TextIOBase | str | os.PathLike,
    records: Iterable[RangeRecord],
    epoch: str = DEFAULT_EPOCH,
    time_system: str = "TDB",
    fmt: str = "kvn",
    originator: str = "relaysim",
    creation_date: str | None = None,
) -> int:
    """Write two-way ranges as a CCSDS TDM to ``dest`` (open text file or path): one
    segment per (orbiter, probe) in order of first appearance, observations sorted by
    receive time.

    Parameters
    ----------
    dest : text file, str or os.PathLike
        Where to write.
    records : iterable of RangeRecord
        The exchanges.
    epoch : str, default DEFAULT_EPOCH
        Calendar instant of t = 0.
    time_system : str, default "TDB"
        TIME_SYSTEM, one of :data:`TIME_SYSTEMS`.
    fmt : str, default "kvn"
        "kvn" or "xml".
    originator : str, default "relaysim"
        ORIGINATOR.
    creation_date : str, optional
        CREATION_DATE (default ``epoch``).

    Returns
    -------
    int
        RANGE observations written.

    Raises
    ------
    ValueError
        If there are no records (a TDM needs at least one segment), or ``fmt`` or
        ``time_system`` is unknown.
    """
    _check_time_system(time_system)
    data_format = _format(fmt)
    tracks: dict[tuple[str, str], list[RangeRecord]] = {}
    for r in records:
        tracks.setdefault((str(r.orbiter), str(r.probe)), []).append(r)
    if not tracks:
        raise ValueError("no ranging records to write: a TDM needs at least one segment")
    segments, n = [], 0
    for (orbiter, probe), recs in tracks.items():
        recs = sorted(recs, key=lambda r: r.t_rx_s)
        stamps = epoch_strings(np.array([r.t_rx_s for r in recs]), epoch)
        obs = [
            TrackingDataObservationType(epoch=s, range=float(r.measured_range_m) / 1000.0)
            for s, r in zip(stamps, recs, strict=True)
        ]
        meta = TdmMetadata(
            comment=[
                "two-way range, orbiter interrogates, probe transponds; RANGE = "
                "c (t_rx - t_tx - processing delay) / 2, time tag = receive at orbiter"
            ],
            data_types="RANGE",
            time_system=time_system,
            start_time=stamps[0],
            stop_time=stamps[-1],
            participant_1=orbiter,
            participant_2=probe,
            mode=ModeType.SEQUENTIAL,
            path="1,2,1",
            timetag_ref=TimetagRefType.RECEIVE,
            range_units=RangeUnitsType.KM,
        )
        segments.append(TdmSegment(metadata=meta, data=TdmData(observation=obs)))
        n += len(obs)
    header = TdmHeader(
        comment=["relaysim orbiter-probe ranging (simulated)"],
        creation_date=creation_date or str(epoch),
        originator=originator,
    )
    tdm = Tdm(header=header, body=TdmBody(segment=segments))
    _emit(dest, NdmIo().to_string(tdm, data_format))
    return n


_RANGE_TO_M = {"km": 1000.0, "KM": 1000.0}


def read_tdm(src, epoch: str = DEFAULT_EPOCH) -> list[RangeTrack]:
    """Parse a TDM of RANGE observations (KVN or XML, open file or path) back to SI
    arrays, receive times relative to ``epoch``. Only RANGE_UNITS km is converted.

    Parameters
    ----------
    src : text file, str or os.PathLike
        The TDM.
    epoch : str, default DEFAULT_EPOCH
        Calendar instant of t = 0.

    Returns
    -------
    list of RangeTrack
        One per segment, in file order (observations without a RANGE left out).

    Raises
    ------
    ValueError
        If the file is not a TDM, or a segment's ranges are in s or RU (they need the
        link's conversion).
    """
    tdm = _load(src)
    if not isinstance(tdm, Tdm):
        raise ValueError(f"not a TDM: parsed as {type(tdm).__name__}")
    out = []
    for seg in tdm.body.segment:
        md = seg.metadata
        units = md.range_units.value if md.range_units is not None else "km"
        if units not in _RANGE_TO_M:
            raise ValueError(f"TDM RANGE_UNITS {units!r} not supported; valid: km")
        obs = [o for o in seg.data.observation if o.range is not None]
        out.append(
            RangeTrack(
                orbiter=md.participant_1,
                probe=md.participant_2 or "",
                time_system=md.time_system,
                mode=md.mode.value if md.mode is not None else "",
                path=md.path or "",
                t_rx_s=seconds_since([o.epoch for o in obs], epoch),
                range_m=np.array([o.range for o in obs], dtype=float) * _RANGE_TO_M[units],
                comments=list(md.comment),
            )
        )
    return out


__all__ = [
    "RangeTrack",
    "read_tdm",
    "write_tdm",
]
