"""Where the experiments find the bundled scenarios (``scenarios/*.toml``): the one
source of every seed's orbits, bodies and probe sites."""

from __future__ import annotations

from pathlib import Path

from ..scenario.load import load_scenario_path
from ..scenario.model import Scenario


def default_scenarios_dir() -> Path:
    """``scenarios/`` of the working directory, else the one beside the package source.

    Returns
    -------
    pathlib.Path
        ``scenarios`` if it holds ``gaspra.toml``, else the repository's ``scenarios/``
        (which need not exist in an installed package).
    """
    here = Path("scenarios")
    if (here / "gaspra.toml").exists():
        return here
    return Path(__file__).resolve().parents[2] / "scenarios"


def bundled_scenario(
    name: str, scenarios_dir: str | Path | None = None, sets: list[str] | None = None
) -> Scenario:
    """The bundled scenario ``name`` (``<scenarios_dir>/<name>.toml``), loaded and checked.

    Parameters
    ----------
    name : str
        File stem, e.g. ``"eros"``.
    scenarios_dir : str or Path, optional
        Directory of the scenario files (default :func:`default_scenarios_dir`).
    sets : list of str, optional
        ``--set`` style overrides (``"duration_orbits=2"``).

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        If the file is missing or does not validate.
    """
    sdir = Path(scenarios_dir) if scenarios_dir else default_scenarios_dir()
    return load_scenario_path(str(sdir / f"{name}.toml"), sets)


__all__ = ["bundled_scenario", "default_scenarios_dir"]
