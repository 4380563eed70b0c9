"""What one run produces: the frozen :class:`RunResult`, and the :class:`RunState` its
stages fill in before it is frozen.

Only the runner and its stages see a :class:`RunState`; everything after the run
(writers, headline figures, experiments, the CLI) gets the immutable, typed
:class:`RunResult`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ..physics.orbit_stats import OrbitStats
from ..physics.surface import Site
from ..physics.trajectory import Trajectory
from ..scenario.model import Scenario

if TYPE_CHECKING:  # the network layer is imported only when a stage runs
    from matplotlib.figure import Figure

    from ..network.ranging import RangingResult
    from ..network.records import NetworkResult

Link = tuple[str, str]
"""An (orbiter, probe) link, by node names."""


@dataclass(frozen=True)
class RunResult:
    """Everything one run of a scenario produced (read-only).

    Parameters
    ----------
    scenario : Scenario
        The validated scenario that was run.
    trajectories : Mapping[str, Trajectory]
        Orbiter name -> its trajectory (body frame, SI units; may end early at an
        impact or escape: see ``Trajectory.status``).
    orbit_stats : tuple of OrbitStats
        Per orbiter, in scenario order.
    tables : Mapping[str, pandas.DataFrame]
        Output table name (the CSV's stem: "orbit", "visibility", "rates", ...) -> table.
    figures : Mapping[str, matplotlib.figure.Figure]
        Figure name (the PNG's stem) -> figure; empty when plots are off.
    timings_s : Mapping[str, float]
        Stage name -> wall time [s].
    notes : tuple of str
        Things the user should know about the run (an impact, a skipped stage, ...).
    sites : tuple of Site
        The probes' sites (body frame [m]), in scenario order.
    windows : Mapping[tuple[str, str], numpy.ndarray]
        (orbiter, probe) -> contact windows, (K, 2) [s].
    light_time_s : Mapping[tuple[str, str], float]
        (orbiter, probe) -> the link's one-way light time [s]: its mean range while
        visible / c. The one definition, used by the network and the ION export.
    ranging : RangingResult or None
        The ranging exchanges and fixes, if the scenario has a [ranging] table.
    network : NetworkResult or None
        The buffers, bit balance and relay matrix, if the network stage ran.
    make_plots : bool
        Whether the run made figures.
    """

    scenario: Scenario
    trajectories: Mapping[str, Trajectory]
    orbit_stats: tuple[OrbitStats, ...]
    tables: Mapping[str, pd.DataFrame]
    figures: Mapping[str, Figure]
    timings_s: Mapping[str, float]
    notes: tuple[str, ...]
    sites: tuple[Site, ...]
    windows: Mapping[Link, np.ndarray]
    light_time_s: Mapping[Link, float]
    ranging: RangingResult | None
    network: NetworkResult | None
    make_plots: bool

    def replace(self, **changes) -> RunResult:
        """A copy with ``changes`` (field name -> new value); mappings are frozen again.

        Parameters
        ----------
        **changes
            Field name -> new value, as for :func:`dataclasses.replace`.

        Returns
        -------
        RunResult
            The new result; the original is unchanged.
        """
        return _frozen(dataclasses.replace(self, **changes))


@dataclass
class RunState:
    """What the stages of one run have produced so far; :meth:`freeze` makes the result.

    The fields are those of :class:`RunResult` (see there for what each holds and its
    units), as mutable dicts and lists that the stages fill in.

    Parameters
    ----------
    scenario : Scenario
        The validated scenario being run.
    trajectories : dict of str to Trajectory
        Orbiter name -> its trajectory.
    orbit_stats : list of OrbitStats
        Per orbiter, in scenario order.
    make_plots : bool, default True
        Whether the stages make figures.
    tables : dict of str to pandas.DataFrame
        Output table name -> table.
    figures : dict of str to matplotlib.figure.Figure
        Figure name -> figure.
    timings_s : dict of str to float
        Stage name -> wall time [s].
    notes : list of str
        Things the user should know about the run.
    sites : list of Site
        The probes' sites, in scenario order.
    windows : dict of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> contact windows, (K, 2) [s].
    light_time_s : dict of tuple[str, str] to float
        (orbiter, probe) -> one-way light time [s].
    ranging : RangingResult or None
        Set by the ranging stage.
    network : NetworkResult or None
        Set by the network stage.
    """

    scenario: Scenario
    trajectories: dict[str, Trajectory]
    orbit_stats: list[OrbitStats]
    make_plots: bool = True
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    figures: dict[str, Figure] = field(default_factory=dict)
    timings_s: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    sites: list[Site] = field(default_factory=list)
    windows: dict[Link, np.ndarray] = field(default_factory=dict)
    light_time_s: dict[Link, float] = field(default_factory=dict)
    ranging: RangingResult | None = None
    network: NetworkResult | None = None

    def freeze(self) -> RunResult:
        """The immutable :class:`RunResult` of this state (copies of every container).

        Returns
        -------
        RunResult
            Mappings as read-only copies, lists as tuples; later changes to this state do
            not reach it.
        """
        return _frozen(
            RunResult(**{f.name: getattr(self, f.name) for f in dataclasses.fields(self)})
        )


def _frozen(r: RunResult) -> RunResult:
    mappings = ("trajectories", "tables", "figures", "timings_s", "windows", "light_time_s")
    sequences = ("orbit_stats", "notes", "sites")
    for name in mappings:
        object.__setattr__(r, name, MappingProxyType(dict(getattr(r, name))))
    for name in sequences:
        object.__setattr__(r, name, tuple(getattr(r, name)))
    return r


__all__ = ["Link", "RunResult", "RunState"]
