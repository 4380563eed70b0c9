"""Seed 000 (ranging, trilateration): the orbiter and probe passes, the noise levels and
the delay analysis."""
