"""CCSDS OEM export of orbiter ephemerides through ``ccsds-ndm``, and its reader.

OEM (``write_oem``): one segment per trajectory, inertial states
(Trajectory.state_inertial: the body frame at t = 0, not rotating), X/Y/Z in km and
X_DOT/Y_DOT/Z_DOT in km/s as the standard requires, written with Python's shortest
round-trip float repr: positions and velocities come back to float64 rounding
(~1e-13 m for a 10 km orbit). REF_FRAME is "ICRF" by default for want of a standard
name for a body-fixed-at-epoch inertial frame; a COMMENT says its orientation is not
tied to ICRF.

Times, formats and the file I/O are :mod:`relaysim.output.ccsds`'s.
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from ccsds_ndm.models.ndmxml4.ndmxml_4_0_0_common_4_0 import (
    OdmHeader,
    PositionTypeUo,
    PositionUnits,
    StateVectorAccType,
    VelocityTypeUo,
    VelocityUnits,
)
from ccsds_ndm.models.ndmxml4.ndmxml_4_0_0_master_4_0 import Oem
from ccsds_ndm.models.ndmxml4.ndmxml_4_0_0_oem_3_0 import (
    OemBody,
    OemData,
    OemMetadata,
    OemSegment,
)
from ccsds_ndm.ndm_io import NdmIo

from relaysim.physics.trajectory import Trajectory

from .ccsds import (
    DEFAULT_EPOCH,
    _check_time_system,
    _emit,
    _format,
    _load,
    epoch_strings,
    seconds_since,
)

FRAME_COMMENT = (
    "Inertial frame = body frame of {body} at START epoch (t = 0 s), non-rotating; "
    "its orientation is NOT tied to ICRF, REF_FRAME is nominal"
)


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


__all__ = [
    "EphemerisSegment",
    "read_oem",
    "write_oem",
]
