"""Emissive surfaces as light points: triangles whose material emits are
sampled in proportion to their power (luminance x area) into `count` points.

Each sample becomes two ORIENTED points, back to back, one per side of the
surface (Cycles' mesh emission is two-sided): a cosine emitter of radiance
L over area A carries intensity L A along its normal. Importance sampling
divides by the triangle's probability, so the points' sum is unbiased for
any count. Points sit one ray offset off their surface so shadow rays to
them stop short of the emitter itself.
"""
from __future__ import annotations

import numpy as np

from ..shading.table import MaterialTable
from ..sampling import rng, stratified_square
from ..scene import LUMINANCE
from ..trace.geometry import Geometry
from ..trace.tracer import surface_steps
from .points import ORIENTED, LightPoints, make_points

EMISSIVE_SOURCE = -1  # LightPoints.source of points from emissive surfaces
ESTIMATE = ((1 / 3, 1 / 3), (2 / 3, 1 / 6), (1 / 6, 2 / 3), (1 / 6, 1 / 6))  # barycentrics


def emissive_light_points(geometry: Geometry, materials: MaterialTable, count: int,
                          seed: int = 0) -> LightPoints:
    """Light points (2 x count) for every emissive triangle, or none; each
    in its triangle's light group."""
    if len(geometry.triangles) == 0 or count <= 0:
        return LightPoints.concatenate([])
    emissive = np.nonzero(materials.emissive[materials._index(geometry.tri_material)])[0]
    if len(emissive) == 0:
        return LightPoints.concatenate([])
    # Power from the radiance at ESTIMATE points of each triangle, both
    # sides (textured emission is sampled by its texture).
    est = np.zeros(len(emissive))
    for b in ESTIMATE:
        bary = np.broadcast_to(np.array(b, np.float64), (len(emissive), 2))
        for side in (1.0, -1.0):
            est += np.maximum(materials.emission_at(geometry, emissive, bary, side) @ LUMINANCE, 0.0)
    power = est / (2 * len(ESTIMATE))
    keep = power > 0
    tris, power = emissive[keep], power[keep]
    if len(tris) == 0:
        return LightPoints.concatenate([])
    v = geometry.vertices.astype(np.float64)
    t = geometry.triangles[tris]
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    weight = power * area
    cdf = np.cumsum(weight)
    if cdf[-1] <= 0:
        return LightPoints.concatenate([])
    u = stratified_square(count, seed)
    # First coordinate, stratified and shuffled, picks the triangle by power...
    pick = (rng(seed + 1).permutation(count) + u[:, 0]) / count
    k = np.minimum(np.searchsorted(cdf, pick * cdf[-1], side="right"), len(tris) - 1)
    # ...and a second uniform pair places the point on it (uniform by area).
    s, r = np.sqrt(u[:, 1]), rng(seed + 2).random(count)
    pos = (1 - s)[:, None] * a[k] + (s * (1 - r))[:, None] * b[k] + (s * r)[:, None] * c[k]
    normal = geometry.geometric_normals[tris[k]]
    probability = weight[k] / cdf[-1]
    scale = (area[k] / (count * probability))[:, None]
    bary = np.stack([s * (1 - r), s * r], -1)
    steps = surface_steps(pos, normal)
    return LightPoints.concatenate([
        make_points(ORIENTED, pos + sign * steps, sign * normal,
                    materials.emission_at(geometry, tris[k], bary, sign) * scale, EMISSIVE_SOURCE,
                    time=geometry.tri_time[tris[k]],  # a moving emitter's copy at its instant
                    group=geometry.tri_group[tris[k]])
        for sign in (1.0, -1.0)])
