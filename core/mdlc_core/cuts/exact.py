"""The exact integrator: every light point for every gather point, each pair
with its own shadow ray. The ground truth for every approximation of the
same discretisation; cost grows with gathers x lights. Pair terms and
shadow rays are the compiled ones of pair_terms.py, the cuts' own."""
from __future__ import annotations

import numpy as np

from ..gather.points import ShadingPoints
from ..jit import jit
from ..passes import SLOTS, lobe_slot
from ..trace.tracer import Tracer
from .arrays import LightArrays, gather_points
from .refine import CutResult
from .pair_terms import pair_counts, pair_term, shadow_ray

PAIRS_PER_BLOCK = 1 << 18


@jit
def _block_rays(gp, lp, lobes, a, b, u, origin, direction, tmax, time, pair):
    """Terms u ((b - a) x M, lobes) of gather points [a, b) with every light
    point, and a shadow ray per pair whose terms are not zero (its index
    into u in `pair`); returns the number of rays."""
    m = len(lp.point)
    n = 0
    for j in range(a, b):
        for i in range(m):
            k = (j - a) * m + i
            uk = u[k]
            if not pair_counts(gp, j, lp, i):
                uk[:] = 0.0  # a pair counts only when its times (and bounces) match
                continue
            wx, wy, wz, dist = pair_term(gp, j, lp, i, lobes, uk)
            lit = False
            for lobe in range(lobes):
                if uk[lobe] > 0.0:
                    lit = True
            if not lit:
                continue
            ox, oy, oz, dx, dy, dz, t = shadow_ray(gp, j, wx, wy, wz, dist, lp, i)
            origin[n, 0], origin[n, 1], origin[n, 2] = ox, oy, oz
            direction[n, 0], direction[n, 1], direction[n, 2] = dx, dy, dz
            tmax[n] = t
            time[n] = gp.time[j]
            pair[n] = k
            n += 1
    return n


@jit
def _block_sum(coefficient, intensity, group, chain, indirect, a, b, u, occluded, transmittance,
               tr, pair, n, out, rays, out_groups, out_passes):
    """out[j] += sum over visible lights i and lobes l of coefficient[j, l]
    x intensity[i] x u[pair (j, i), l] x T (with media, the transmittance
    of the pair's shadow ray, kept per pair in tr), and the same into out_groups[j,
    group[i]] when there are groups and into out_passes[j, slot] (by the
    gather point's chain, the lobe and whether i is a VPL, passes.py) when
    asked for; rays[j] counts the shadow rays."""
    split = out_groups.shape[0] > 0
    passes = out_passes.shape[0] > 0
    media = 1 if transmittance.shape[0] > 0 else 0
    m = len(intensity)
    if media:
        tr[:] = 1.0
    for r in range(n):
        k = pair[r]
        rays[a + k // m] += 1
        if occluded[r]:
            u[k, :] = 0.0
        elif media:
            for c in range(3):
                tr[k, c] = transmittance[r, c]
    for j in range(a, b):
        for i in range(m):
            k = (j - a) * m + i
            g = group[i] if split else -1
            for lobe in range(u.shape[1]):
                if u[k, lobe] > 0.0:
                    s = lobe_slot(chain[j], lobe, indirect[i])
                    for c in range(3):
                        value = (coefficient[j, lobe, c] * intensity[i, c] * u[k, lobe]
                                 * tr[k * media, c])
                        out[j, c] += value
                        if g >= 0:
                            out_groups[j, g, c] += value
                        if passes:
                            out_passes[j, s, c] += value


def shade_exact(points: ShadingPoints, lp: LightArrays, tracer: Tracer, light_groups: int = 0,
                light_passes: bool = False, media=None) -> CutResult:
    """Every light point of lp (cuts/arrays.light_arrays) for every gather
    point, in blocks of about PAIRS_PER_BLOCK pairs (one Embree batch
    each), as a CutResult per gather point: radiance (P, 3), the pairs
    (cut_size, all M), error bound 0, shadow rays, and, with light_groups >
    0, the radiance of each group and, with light_passes, of each light
    pass; media: as for refine.shade_cuts."""
    n, m = len(points), len(lp.point)
    out = np.zeros((n, 3))
    rays = np.zeros(n, np.int64)
    out_groups = np.zeros((n if light_groups else 0, max(1, light_groups), 3))
    out_passes = np.zeros((n if light_passes else 0, SLOTS, 3))
    if n and m:
        _sum_blocks(points, lp, tracer, media, out, rays, out_groups, out_passes)
    return CutResult(out, np.full(n, m, np.int64), np.zeros(n), rays,
                     out_groups if light_groups else None, out_passes if light_passes else None)


def _sum_blocks(points, lp, tracer, media, out, rays, out_groups, out_passes):
    """Add every block of pairs into out, rays, out_groups and out_passes."""
    gp = gather_points(points)
    coefficient = np.ascontiguousarray(points.coefficient, np.float64)
    m = len(lp.point)
    block = max(1, PAIRS_PER_BLOCK // m)
    size = block * m
    u = np.zeros((size, points.lobes))
    origin, direction = np.zeros((size, 3), np.float32), np.zeros((size, 3), np.float32)
    tmax, time = np.zeros(size, np.float32), np.zeros(size, np.int32)
    pair = np.zeros(size, np.int64)
    tr = np.ones((size if media is not None else 1, 3))
    transmittance = np.ones((0, 3))
    for a in range(0, len(points), block):
        b = min(len(points), a + block)
        k = _block_rays(gp, lp, points.lobes, a, b, u, origin, direction, tmax, time, pair)
        rays_ = origin[:k], direction[:k], tmax[:k], time[:k]
        occluded = tracer.occluded(*rays_)
        if media is not None:
            transmittance = media.transmittance(*rays_, occluded)
        _block_sum(coefficient, lp.intensity, lp.group, gp.chain, lp.indirect, a, b, u, occluded,
                   transmittance, tr, pair, k, out, rays, out_groups, out_passes)
