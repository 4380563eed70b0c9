"""One-point polyhedron kernels for the integrator (numba when installed, else numpy).

The integrator asks for the acceleration of one point per stage, and the impact event
for the mesh's solid angle at one point per step; the batched numpy path of
:class:`~relaysim.physics.polyhedron.Polyhedron` pays its array overhead per call
(about 1 ms at 1,708 facets). This loop (Werner & Scheeres 1996, the same terms) runs
compiled in tens of microseconds; :func:`compiled` returns it compiled, or None
without numba (the class then keeps its numpy path; both give the same numbers to
rounding, ``tests/test_polyhedron.py``).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .jit import compile_or_none


def field_one(x, y, z, v, edge_ends, edge_e, edge_len, facets, face_f, g_rho, acceleration):
    """At one point: the acceleration G rho (sum_f F_f r_f w_f - sum_e E_e r_e L_e) and
    the sum of the facets' signed solid angles w_f (4 pi inside, 0 outside).

    Parameters
    ----------
    x, y, z : float
        The point [m], body frame.
    v : ndarray (V, 3)
        Vertices [m].
    edge_ends : ndarray (E, 2) of int64
        Each undirected edge's vertices.
    edge_e : ndarray (E, 3, 3)
        Edge dyads E_e (summed over the edge's two facets).
    edge_len : ndarray (E,)
        Edge lengths [m].
    facets : ndarray (F, 3) of int64
        Outward triangles.
    face_f : ndarray (F, 3, 3)
        Face dyads n n^T.
    g_rho : float
        G times the density [1/s^2].
    acceleration : bool
        False: the solid angles only (the impact event), the acceleration is 0.

    Returns
    -------
    tuple of float
        (ax, ay, az) [m/s^2] and the solid-angle sum [sr].
    """
    n = v.shape[0]
    rel = np.empty((n, 3))
    dist = np.empty(n)
    for k in range(n):
        a, b, c = v[k, 0] - x, v[k, 1] - y, v[k, 2] - z
        rel[k, 0], rel[k, 1], rel[k, 2] = a, b, c
        dist[k] = math.sqrt(a * a + b * b + c * c)
    ax = ay = az = 0.0
    if acceleration:
        for e in range(edge_ends.shape[0]):
            i, j = edge_ends[e, 0], edge_ends[e, 1]
            s = dist[i] + dist[j]
            le = math.log((s + edge_len[e]) / (s - edge_len[e]))
            rx, ry, rz = rel[i, 0], rel[i, 1], rel[i, 2]
            ax -= (edge_e[e, 0, 0] * rx + edge_e[e, 0, 1] * ry + edge_e[e, 0, 2] * rz) * le
            ay -= (edge_e[e, 1, 0] * rx + edge_e[e, 1, 1] * ry + edge_e[e, 1, 2] * rz) * le
            az -= (edge_e[e, 2, 0] * rx + edge_e[e, 2, 1] * ry + edge_e[e, 2, 2] * rz) * le
    total = 0.0
    for f in range(facets.shape[0]):
        i, j, k = facets[f, 0], facets[f, 1], facets[f, 2]
        px, py, pz = rel[i, 0], rel[i, 1], rel[i, 2]
        qx, qy, qz = rel[j, 0], rel[j, 1], rel[j, 2]
        cx, cy, cz = rel[k, 0], rel[k, 1], rel[k, 2]
        num = px * (qy * cz - qz * cy) + py * (qz * cx - qx * cz) + pz * (qx * cy - qy * cx)
        di, dj, dk = dist[i], dist[j], dist[k]
        den = (
            di * dj * dk
            + di * (qx * cx + qy * cy + qz * cz)
            + dj * (cx * px + cy * py + cz * pz)
            + dk * (px * qx + py * qy + pz * qz)
        )
        w = 2.0 * math.atan2(num, den)
        total += w
        if acceleration:
            ax += (face_f[f, 0, 0] * px + face_f[f, 0, 1] * py + face_f[f, 0, 2] * pz) * w
            ay += (face_f[f, 1, 0] * px + face_f[f, 1, 1] * py + face_f[f, 1, 2] * pz) * w
            az += (face_f[f, 2, 0] * px + face_f[f, 2, 1] * py + face_f[f, 2, 2] * pz) * w
    return g_rho * ax, g_rho * ay, g_rho * az, total


@functools.cache
def compiled():
    """:func:`field_one` compiled by numba (cached), or None without numba.

    Returns
    -------
    callable or None
        The compiled kernel.
    """
    return compile_or_none(field_one, __file__)


__all__ = ["compiled", "field_one"]
