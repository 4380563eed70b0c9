"""Position estimation from ranges: trilateration and the Cramér-Rao bound."""

from .bounds import BoundResult, pdop, range_crlb
from .fixes import BatchFixResult, FixResult
from .least_squares import least_squares_fix
from .trilateration import (
    FIX_METHODS,
    gauss_newton_batch,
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
