"""The exact integrator: every light point for every gather point, each pair
with its own shadow ray. The ground truth for every approximation of the
same discretisation; cost grows with gathers x lights."""
from __future__ import annotations

import numpy as np

from .lights import LightPoints
from .shading import pair_values
from .tracer import Tracer, offset_origins

PAIRS_PER_BLOCK = 1 << 18


def shade_exact(position: np.ndarray, normal: np.ndarray, geometric_normal: np.ndarray,
                coefficient: np.ndarray, lights: LightPoints, tracer: Tracer) -> np.ndarray:
    """Radiance (N, 3) reaching the eye from N gather points.

    coefficient (N, 3) is S_j * albedo / pi; normals face the eye.
    """
    n, m = len(position), len(lights)
    out = np.zeros((n, 3))
    if n == 0 or m == 0:
        return out
    block = max(1, PAIRS_PER_BLOCK // m)
    for a in range(0, n, block):
        b = min(n, a + block)
        gi = np.repeat(np.arange(a, b), m)
        li = np.tile(np.arange(m), b - a)
        value, w, dist = pair_values(position[gi], normal[gi], coefficient[gi], lights, li)
        live = value.max(axis=1) > 0.0
        if not live.any():
            continue
        gi, value, w, dist = gi[live], value[live], w[live], dist[live]
        origins = offset_origins(position[gi], geometric_normal[gi], w)
        # Shorten by the origin offset so the ray stops short of the light point.
        tmax = dist * (1.0 - 1e-6) - 1e-6
        blocked = tracer.occluded(origins, w, tmax)
        value[blocked] = 0.0
        for c in range(3):
            out[:, c] += np.bincount(gi, weights=value[:, c], minlength=n)[:n]
    return out
