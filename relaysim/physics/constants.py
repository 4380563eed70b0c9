"""Physical constants (SI)."""

G_M3_KG_S2 = 6.67430e-11
"""Newtonian constant of gravitation, CODATA 2018 [m^3 kg^-1 s^-2]."""

C_M_S = 299_792_458.0
"""Speed of light in vacuum [m/s]."""

__all__ = ["G_M3_KG_S2", "C_M_S"]
