"""Seed 001 (Getzandanner: navigation strategies, the Nereus DRM) reproduced.

:func:`~.reproduce001.run_seed001` runs every experiment; the modules are the set-up and
its choices (:mod:`.setup`), the compiled dynamics (:mod:`.kernel`), the nominal
trajectory (:mod:`.reference`), the data on it (:mod:`.tracking`), the linear covariance
analysis and bounds (:mod:`.covariance001`), the Monte Carlo members
(:mod:`.montecarlo001`) and the figures (:mod:`.figures001`).
"""
