"""The exact integrator: every light point for every gather point, each pair
with its own shadow ray. The ground truth for every approximation of the
same discretisation; cost grows with gathers x lights."""
from __future__ import annotations

import numpy as np

from ..gather.points import ShadingPoints
from ..lights.points import LightPoints
from ..trace.shadow import shadow_rays
from ..trace.tracer import Tracer, surface_steps
from .pair_terms import shading_terms

PAIRS_PER_BLOCK = 1 << 18


def shade_exact(points: ShadingPoints, lights: LightPoints,
                tracer: Tracer) -> tuple[np.ndarray, np.ndarray]:
    """Radiance (P, 3) reaching the eye from the gather points, and the
    shadow rays traced for each (P,).

    For a block of B gather points each lobe's pair terms form a (B, M)
    matrix T_l; pairs whose light point exists at another time instant than
    the gather point and shadow rays zero entries, and the radiance is sum
    over lobes of coefficient_l * (T_l @ I).
    """
    n, m = len(points), len(lights)
    out = np.zeros((n, 3))
    rays = np.zeros(n, np.int64)
    if n == 0 or m == 0:
        return out, rays
    every_light = np.arange(m)[None, :]
    timed = (lights.time >= 0).any()
    steps = surface_steps(points.position, points.geometric_normal)
    block = max(1, PAIRS_PER_BLOCK // (m * points.lobes))
    for a in range(0, n, block):
        b = min(n, a + block)
        rows = np.arange(a, b)[:, None]
        t, w, dist = shading_terms(points, rows, lights, every_light)
        if timed:  # a pair counts only when its times match
            t *= ((lights.time[None, :] < 0)
                  | (lights.time[None, :] == points.time[a:b, None]))[..., None]
        gi, li = np.nonzero(t.max(axis=-1) > 0.0)
        if len(gi) == 0:
            continue
        j = a + gi
        rays += np.bincount(j, minlength=n)
        origins, wl, tmax = shadow_rays(points, j, steps[j], w[gi, li], dist[gi, li],
                                        lights.position[li])
        blocked = tracer.occluded(origins, wl, tmax, points.time[j])
        t[gi[blocked], li[blocked]] = 0.0
        for lobe in range(points.lobes):
            out[a:b] += points.coefficient[a:b, lobe] * (t[..., lobe] @ lights.intensity)
    return out, rays
