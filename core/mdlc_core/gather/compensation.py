"""Bias compensation of the VPL clamp (Kollig and Keller 2004), as more
gather points.

VPLs light a point at distance d with 1 / max(d^2, c^2) (lights/vpl.py:
c = clamp x the scene's half-diagonal), which removes the blotches of the
1 / d^2 singularity but also the light that surfaces closer than c
exchange (darker corners). The missing part at a surface point x is

  L_r(x) = integral over directions w of f(x, w) L(y) cos(theta) (1 - d^2 / c^2)+ dw,

where y is the surface seen from x along w at distance d and L(y) the
light y reflects towards x: what a gather point at y, shaded towards x,
sums over the light points (direct and VPLs) in the same cut. So each
surface gather point traces one cosine-distributed ray of length c; a hit
becomes a compensation gather point at y with lobe weights
(x's diffuse weight x pi x (1 - d^2 / c^2)) times y's own lobes
(albedo / pi, F0, white), in the same pixel, time instant and
light seed.

Bounces stay those of the scene: y adds one, so a point of level k
(descending from an eye gather point through k compensation rays) sees
light of at most B - k bounces (ShadingPoints.bounce_limit; B the VPL
paths' bounces), and compensates in turn while it sees VPLs. Level B sees
direct light only, which is not clamped, so the estimator is unbiased for
the diffuse lobes of surface points. Glossy lobes and volume points keep
the clamp's bias, and the ray from x to y ignores media.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..shading.table import LIGHT_PATH_RAY, MaterialTable
from ..sampling import cosine_hemisphere, to_frames
from ..trace.geometry import Geometry
from ..trace.shadow import hit_terminators
from ..trace.surface import surface_hits
from ..trace.tracer import Tracer, offset_origins
from .eye import hashed_uniforms
from .points import ShadingPoints

SALT = 0x6B43  # hashed_uniforms' salt of the first level (level k + 1 adds k)


def _level(points: ShadingPoints, key: np.ndarray, geometry: Geometry,
           materials: MaterialTable, tracer: Tracer, radius: float, salt: int):
    """One level: the compensation points of `points`' surface points that
    have a diffuse weight and see VPLs (bounce_limit >= 1), with the index
    of the point each comes from."""
    diffuse = points.coefficient[:, 0]
    src = np.nonzero(~points.volume & (diffuse.max(axis=1) > 0)
                     & (points.bounce_limit >= 1))[0]
    if len(src) == 0:
        return None, src
    u = hashed_uniforms(key[src], 2, salt)
    d = to_frames(cosine_hemisphere(u), points.normal[src])
    # A direction below the geometric surface (shading normals) finds nothing.
    up = np.einsum("ij,ij->i", d, points.geometric_normal[src]) > 0
    src, d = src[up], d[up]
    o = offset_origins(points.position[src], points.geometric_normal[src], d)
    tri, t, hu, hv = tracer.intersect_light(o, d, np.full(len(src), radius),
                                            points.time[src])
    hit = (tri >= 0) & (t < radius)
    src, d, o, tri, t, hu, hv = src[hit], d[hit], o[hit], tri[hit], t[hit], hu[hit], hv[hit]
    if len(src) == 0:
        return None, src
    sh = surface_hits(geometry, o, d, tri, t, hu, hv)
    lobes = materials.shade(sh, geometry, LIGHT_PATH_RAY).lobes
    # x's diffuse weight S rho / pi over the cosine pdf cos / pi, times the
    # part of the geometric term the clamp removed.
    carry = diffuse[src] * (np.pi * (1.0 - (t / radius) ** 2))[:, None]
    lobe_weights = [lobes.diffuse / np.pi]
    if lobes.white.any():
        lobe_weights += [lobes.f0, np.repeat(lobes.white[:, None], 3, axis=1)]
    coefficient = np.stack([carry * w for w in lobe_weights], axis=1)
    terminator, cutoff = hit_terminators(geometry, tri, hu, hv, sh.geometric_normal)
    smooth = bool((cutoff > 0).any())
    return ShadingPoints(sh.position, sh.normal, sh.geometric_normal, -d, lobes.alpha,
                         coefficient, points.light_seed[src], points.time[src],
                         terminator if smooth else None, cutoff if smooth else None,
                         points.chain[src],
                         bounce_limit=points.bounce_limit[src] - 1), src


def compensation_points(points: ShadingPoints, key: np.ndarray, geometry: Geometry,
                        materials: MaterialTable, tracer: Tracer, radius: float,
                        bounces: int):
    """The compensation points of `points` (every level) and, for each, the
    index into `points` of the gather point it descends from; key (P,) a
    64-bit key per point (the same in every band and process), bounces
    the VPL paths' most hits B. (None, empty) when there are none."""
    level = replace(points, bounce_limit=np.minimum(points.bounce_limit, bounces))
    found, origin = [], []
    level_key, level_origin = key, np.arange(len(points))
    for k in range(bounces):
        more, src = _level(level, level_key, geometry, materials, tracer, radius, SALT + k)
        if more is None:
            break
        found.append(more)
        level_origin = level_origin[src]
        origin.append(level_origin)
        level, level_key = more, level_key[src]
    if not found:
        return None, np.zeros(0, np.int64)
    out = found[0]
    for more in found[1:]:
        out = ShadingPoints.concatenate(out, more)
    return out, np.concatenate(origin)
