"""relaysim: a discrete-event simulator of the local network around a small body.

The curated public API (everything else is reachable through its module, but may change):

>>> import relaysim
>>> sc = relaysim.load_scenario_path("scenarios/gaspra.toml")      # doctest: +SKIP
>>> result = relaysim.run_scenario(sc)                             # doctest: +SKIP
>>> result.tables["visibility"]                                    # doctest: +SKIP
"""

from importlib.metadata import PackageNotFoundError, version

from .physics.body import CATALOGUE, Ellipsoid
from .physics.gravity import GRAVITY_MODELS, gravity_model
from .physics.propagate import (
    PropagationSettings,
    jacobi_integral,
    normalized_to_si,
    osculating_period_s,
    propagate,
)
from .physics.surface import Site, paper_layout, site_from_latlon
from .physics.trajectory import Trajectory
from .physics.window_stats import window_stats
from .physics.windows import find_windows, find_windows_many
from .runner.run import RunResult, run_scenario, write_result
from .scenario.load import ScenarioError, load_scenario, load_scenario_path

try:
    __version__ = version("relaysim")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0+unknown"

__all__ = [
    "CATALOGUE",
    "Ellipsoid",
    "GRAVITY_MODELS",
    "gravity_model",
    "PropagationSettings",
    "propagate",
    "jacobi_integral",
    "normalized_to_si",
    "osculating_period_s",
    "Trajectory",
    "Site",
    "site_from_latlon",
    "paper_layout",
    "find_windows",
    "find_windows_many",
    "window_stats",
    "ScenarioError",
    "load_scenario",
    "load_scenario_path",
    "RunResult",
    "run_scenario",
    "write_result",
    "__version__",
]
