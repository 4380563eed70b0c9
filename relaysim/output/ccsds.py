"""CCSDS exports through ``ccsds-ndm``: orbiter ephemerides as OEM, two-way ranges as TDM.

Times: simulation time t_s (float seconds) is mapped to calendar epochs as
``epoch + t_s`` with ``epoch`` the calendar instant of t_s = 0 (default
2026-01-01T00:00:00) in ``time_system`` (default TDB). Epochs are written with 9
decimals (nanoseconds), so times round-trip to <= 0.5 ns plus float64 rounding of t_s.
No leap seconds are applied (exact for TDB/TT/TAI; for UTC the span must not cross one).

OEM (``write_oem``): one segment per trajectory, inertial states
(Trajectory.state_inertial: the body frame at t = 0, not rotating), X/Y/Z in km and
X_DOT/Y_DOT/Z_DOT in km/s as the standard requires, written with Python's shortest
round-trip float repr: positions and velocities come back to float64 rounding
(~1e-13 m for a 10 km orbit). REF_FRAME is "ICRF" by default for want of a standard
name for a body-fixed-at-epoch inertial frame; a COMMENT says its orientation is not
tied to ICRF.

TDM (``write_tdm``): one segment per (orbiter, probe) pair, PARTICIPANT_1 = orbiter,
PARTICIPANT_2 = probe, MODE = SEQUENTIAL, PATH = 1,2,1, TIMETAG_REF = RECEIVE,
RANGE_UNITS = km; one RANGE per exchange at its receive time t_rx_s. RANGE is the
record's measured_range_m (c (t_rx - t_tx - d) / 2, the one-way equivalent) in km. The
transmit time is not a TDM observable of a RANGE line, so it does not round-trip.

Formats: "kvn" (default) or "xml", both written and read by ccsds-ndm (ndmxml 4 models).
"""

from __future__ import annotations

import io
import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
from ccsds_ndm.mapping import NDMFileFormats
from ccsds_ndm.models.ndmxml4.ndmxml_4_0_0_common_4_0 import (
    OdmHeader,
    PositionTypeUo,
    PositionUnits,
    StateVectorAccType,
    VelocityTypeUo,
    VelocityUnits,
)
from ccsds_ndm.models.ndmxml4.ndmxml_4_0_0_master_4_0 import Oem, Tdm
from ccsds_ndm.models.ndmxml4.ndmxml_4_0_0_oem_3_0 import (
    OemBody,
    OemData,
    OemMetadata,
    OemSegment,
)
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

from relaysim.physics.registry import lookup
from relaysim.physics.trajectory import Trajectory

DEFAULT_EPOCH = "2026-01-01T00:00:00"
FORMATS = {"kvn": NDMFileFormats.KVN, "xml": NDMFileFormats.XML}
TIME_SYSTEMS = ("TDB", "TT", "TAI", "UTC", "GPS", "TCB", "TCG", "UT1", "MET", "MRT", "SCLK")
FRAME_COMMENT = (
    "Inertial frame = body frame of {body} at START epoch (t = 0 s), non-rotating; "
    "its orientation is NOT tied to ICRF, REF_FRAME is nominal"
)


class RangeRecord(Protocol):
    """What :func:`write_tdm` needs of a ranging record (network layer's RangeRecord).

    Attributes
    ----------
    t_tx_s, t_rx_s : float
        Transmit and receive times at the orbiter [s].
    orbiter, probe : str
        The node names.
    measured_range_m : float
        One-way-equivalent range c (t_rx - t_tx - d) / 2 [m].
    """

    t_tx_s: float
    t_rx_s: float
    orbiter: str
    probe: str
    measured_range_m: float


@dataclass(frozen=True)
class EphemerisSegment:
    """One OEM segment read back.

    Parameters
    ----------
    object_name, center_name, ref_frame, time_system : str
        The segment's metadata.
    t_s : numpy.ndarray
        (N,) seconds since the reader's ``epoch`` [s].
    state_m : numpy.ndarray
        (N, 6) states [m, m/s] in the file's inertial frame.
    comments : list of str
        The metadata's COMMENT lines.
    """

    object_name: str
    center_name: str
    ref_frame: str
    time_system: str
    t_s: np.ndarray
    state_m: np.ndarray
    comments: list[str] = field(default_factory=list)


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


# ---------------------------------------------------------------------------- OEM


def write_oem(
    dest: io.TextIOBase | str | os.PathLike,
    trajectories: Trajectory | Sequence[Trajectory],
    step_s: float,
    center_name: str,
    epoch: str = DEFAULT_EPOCH,
    time_system: str = "TDB",
    ref_frame: str = "ICRF",
    fmt: str = "kvn",
    originator: str = "relaysim",
    creation_date: str | None = None,
) -> int:
    """Write trajectories' inertial states sampled every <= ``step_s`` [s] (both ends
    included) as a CCSDS OEM to ``dest`` (open text file or path). CENTER_NAME is
    ``center_name`` (the body), OBJECT_NAME/OBJECT_ID the trajectory name. A trajectory
    that ended early (impact/escape) gets a COMMENT with its status and message.
    ``creation_date`` defaults to ``epoch`` so output is reproducible.

    Parameters
    ----------
    dest : text file, str or os.PathLike
        Where to write.
    trajectories : Trajectory or sequence of Trajectory
        One segment each.
    step_s : float
        Largest sampling step [s] (> 0).
    center_name : str
        CENTER_NAME (the body).
    epoch : str, default DEFAULT_EPOCH
        Calendar instant of t = 0.
    time_system : str, default "TDB"
        TIME_SYSTEM, one of :data:`TIME_SYSTEMS`.
    ref_frame : str, default "ICRF"
        REF_FRAME (nominal, see the module docstring).
    fmt : str, default "kvn"
        "kvn" or "xml".
    originator : str, default "relaysim"
        ORIGINATOR.
    creation_date : str, optional
        CREATION_DATE (default ``epoch``).

    Returns
    -------
    int
        State vectors written.

    Raises
    ------
    ValueError
        If ``step_s`` is not > 0, or ``fmt`` or ``time_system`` is unknown.
    """
    _check_time_system(time_system)
    data_format = _format(fmt)
    if not step_s > 0:
        raise ValueError(f"step_s must be > 0, got {step_s}")
    if isinstance(trajectories, Trajectory):
        trajectories = [trajectories]
    segments, n = [], 0
    for tr in trajectories:
        t = tr.sample_times(step_s)
        s_km = tr.state_inertial(t).reshape(-1, 6) / 1000.0
        stamps = epoch_strings(t, epoch)
        vectors = [
            StateVectorAccType(
                epoch=stamp,
                x=PositionTypeUo(value=float(row[0]), units=PositionUnits.KM),
                y=PositionTypeUo(value=float(row[1]), units=PositionUnits.KM),
                z=PositionTypeUo(value=float(row[2]), units=PositionUnits.KM),
                x_dot=VelocityTypeUo(value=float(row[3]), units=VelocityUnits.KM_S),
                y_dot=VelocityTypeUo(value=float(row[4]), units=VelocityUnits.KM_S),
                z_dot=VelocityTypeUo(value=float(row[5]), units=VelocityUnits.KM_S),
            )
            for stamp, row in zip(stamps, s_km, strict=True)
        ]
        comments = [FRAME_COMMENT.format(body=center_name)]
        if tr.status != "ok":
            comments.append(f"trajectory status {tr.status}: {tr.message}")
        meta = OemMetadata(
            comment=comments,
            object_name=tr.name,
            object_id=tr.name,
            center_name=center_name,
            ref_frame=ref_frame,
            time_system=time_system,
            start_time=stamps[0],
            stop_time=stamps[-1],
        )
        segments.append(OemSegment(metadata=meta, data=OemData(state_vector=vectors)))
        n += len(vectors)
    header = OdmHeader(
        comment=["relaysim orbiter ephemeris (simulated)"],
        creation_date=creation_date or str(epoch),
        originator=originator,
    )
    oem = Oem(header=header, body=OemBody(segment=segments))
    _emit(dest, NdmIo().to_string(oem, data_format))
    return n


def read_oem(src, epoch: str = DEFAULT_EPOCH) -> list[EphemerisSegment]:
    """Parse an OEM (KVN or XML, open file or path) back to SI arrays, times relative
    to ``epoch``. Positions/velocities without a units attribute are km and km/s.

    Parameters
    ----------
    src : text file, str or os.PathLike
        The OEM.
    epoch : str, default DEFAULT_EPOCH
        Calendar instant of t = 0.

    Returns
    -------
    list of EphemerisSegment
        One per segment, in file order.

    Raises
    ------
    ValueError
        If the file is not an OEM.
    """
    oem = _load(src)
    if not isinstance(oem, Oem):
        raise ValueError(f"not an OEM: parsed as {type(oem).__name__}")
    out = []
    for seg in oem.body.segment:
        md, svs = seg.metadata, seg.data.state_vector
        state_km = np.array(
            [
                [sv.x.value, sv.y.value, sv.z.value, sv.x_dot.value, sv.y_dot.value, sv.z_dot.value]
                for sv in svs
            ],
            dtype=float,
        ).reshape(-1, 6)
        out.append(
            EphemerisSegment(
                object_name=md.object_name,
                center_name=md.center_name,
                ref_frame=md.ref_frame,
                time_system=md.time_system,
                t_s=seconds_since([sv.epoch for sv in svs], epoch),
                state_m=state_km * 1000.0,
                comments=list(md.comment),
            )
        )
    return out


# ---------------------------------------------------------------------------- TDM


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
    "DEFAULT_EPOCH",
    "FORMATS",
    "TIME_SYSTEMS",
    "EphemerisSegment",
    "RangeRecord",
    "RangeTrack",
    "epoch_strings",
    "read_oem",
    "read_tdm",
    "seconds_since",
    "write_oem",
    "write_tdm",
]
