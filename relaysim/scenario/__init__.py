"""Scenario files: the key schema, loading and validation, overrides, the cost estimate.

:func:`~relaysim.scenario.load.load_scenario` turns a TOML file (with ``--set``
overrides) into a frozen, SI-unit :class:`~relaysim.scenario.model.Scenario`, collecting
every problem as a message naming its key; :mod:`~relaysim.scenario.keys` is the one
schema of keys, units, defaults and bounds; :mod:`~relaysim.scenario.cost` refuses a run
that would not finish in minutes and a few GB.
"""
