"""The exact integrator: every light point for every gather point, each pair
with its own shadow ray. The ground truth for every approximation of the
same discretisation; cost grows with gathers x lights."""
from __future__ import annotations

import numpy as np

from .lights import LightPoints
from .shading import pair_terms
from .tracer import Tracer, shadow_rays, surface_steps

PAIRS_PER_BLOCK = 1 << 18


def shade_exact(position: np.ndarray, normal: np.ndarray, geometric_normal: np.ndarray,
                coefficient: np.ndarray, lights: LightPoints, tracer: Tracer) -> np.ndarray:
    """Radiance (N, 3) reaching the eye from N gather points.

    coefficient (N, 3) is S_j * albedo / pi; normals face the eye. For a
    block of B gather points the pair factors form a (B, M) matrix G; shadow
    rays zero its occluded entries and the radiance is coefficient * (G @ I).
    """
    n, m = len(position), len(lights)
    out = np.zeros((n, 3))
    if n == 0 or m == 0:
        return out
    every_light = np.arange(m)[None, :]
    steps = surface_steps(position, geometric_normal)
    block = max(1, PAIRS_PER_BLOCK // m)
    for a in range(0, n, block):
        b = min(n, a + block)
        g, w, dist = pair_terms(position[a:b, None], normal[a:b, None], lights, every_light)
        gi, li = np.nonzero(g > 0.0)
        if len(gi) == 0:
            continue
        j = a + gi
        origins, wl, tmax = shadow_rays(position[j], geometric_normal[j], steps[j],
                                        w[gi, li], dist[gi, li], lights.position[li])
        blocked = tracer.occluded(origins, wl, tmax)
        g[gi[blocked], li[blocked]] = 0.0
        out[a:b] = coefficient[a:b] * (g @ lights.intensity)
    return out
