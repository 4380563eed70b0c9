"""The numerical core: bodies, gravity, orbit propagation, surface sites, visibility,
contact windows and light time (numpy/scipy only; SI units, body frame).

Modules: :mod:`~relaysim.physics.body` (triaxial ellipsoids and the catalogue),
:mod:`~relaysim.physics.gravity` (point mass, C20/C22, exact ellipsoid),
:mod:`~relaysim.physics.propagate` (the rotating-frame equations of motion and their
integrators), :mod:`~relaysim.physics.trajectory` (dense output),
:mod:`~relaysim.physics.orbit_stats`,
:mod:`~relaysim.physics.surface` (probe sites), :mod:`~relaysim.physics.visibility` and
:mod:`~relaysim.physics.windows` (elevation and contact windows),
:mod:`~relaysim.physics.lighttime` (two-way light time) and
:mod:`~relaysim.physics.registry` (the one lookup by name).
"""
