"""Position estimation from ranges: trilateration and the Cramér-Rao bound."""

from .bounds import BoundResult, pdop, range_crlb
from .trilateration import (
    FIX_METHODS,
    BatchFixResult,
    FixResult,
    gauss_newton_batch,
    least_squares_fix,
    lls_batch,
    three_sphere_batch,
    trilaterate,
    trilaterate_batch,
)

__all__ = [
    "BoundResult",
    "pdop",
    "range_crlb",
    "FIX_METHODS",
    "BatchFixResult",
    "FixResult",
    "gauss_newton_batch",
    "least_squares_fix",
    "lls_batch",
    "three_sphere_batch",
    "trilaterate",
    "trilaterate_batch",
]
