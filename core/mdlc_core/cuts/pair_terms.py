"""The unoccluded pair term S_j M_ji G_ji I_i for gather/light pairs.

M is a sum of lobes, each a scalar term times an RGB weight of the gather
point (ShadingPoints.coefficient): the diffuse lobe max(0, n . w_i) with
weight S_j albedo / pi and, for glossy points, the GGX terms s(1 - k) and
s k with weights S_j F0 and S_j white (bsdf/microfacet.py). G is
1 / max(d^2 + falloff_offset, min_distance2) for positional lights (times the emitter cosine
and spread for ORIENTED points, the spot mask for spots) and 1 for
DIRECTIONAL ones. The visibility V is traced separately by the caller.

Pairs are given by broadcasting: gather arrays of shape (..., 3) and a light
index array broadcastable against their leading shape: (P, 3) with (P,)
for a list of pairs, or (B, 1, 3) with (1, M) for every pair of B gather
points and M lights.
"""
from __future__ import annotations

import numpy as np

from ..bsdf.microfacet import lobe_terms
from ..gather.points import ShadingPoints
from ..lights.points import DIRECTIONAL, NO_SPOT, ORIENTED, LightPoints


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot products over the last axis."""
    return np.einsum("...i,...i->...", a, b)


def _smoothstep(t: np.ndarray) -> np.ndarray:
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def spot_attenuation(local: np.ndarray, cos_half, smooth) -> np.ndarray:
    """Cycles' spot_light_attenuation: `local` are directions from the light to
    the shaded points in the light's (scaled) local frame, cone along -Z."""
    z = -local[..., 2] / np.maximum(np.linalg.norm(local, axis=-1), 1e-30)
    hard = ~np.isfinite(smooth)
    return np.where(hard, (z > cos_half).astype(np.float64),
                    _smoothstep((z - cos_half) * np.where(hard, 0.0, smooth)))


def spread_attenuation(cos_emit: np.ndarray, tan_half, norm) -> np.ndarray:
    """Area-light spread attenuation, max((tan h - tan theta) * norm, 0)."""
    c = np.maximum(cos_emit, 1e-12)
    tan_t = np.sqrt(np.maximum(0.0, 1.0 - c * c)) / c
    finite = np.isfinite(tan_half)
    return np.where(finite, np.maximum((np.where(finite, tan_half, 0.0) - tan_t) * norm, 0.0), 1.0)


def pair_terms(position: np.ndarray, normal: np.ndarray, lights: LightPoints, li: np.ndarray,
               wo: np.ndarray | None = None, alpha: np.ndarray | None = None):
    """Geometry of pairs: returns g (...), the scalar factor such that the
    pair's unoccluded diffuse value is S_j albedo / pi * I_li * g, or with wo
    and alpha given, terms (..., 3) of the three lobes (g, G s(1 - k), G s k);
    w (..., 3), the unit direction to the light; dist (...), the distance to
    the light point (inf for DIRECTIONAL)."""
    kind = lights.kind[li]
    target = lights.position[li]
    directional = kind == DIRECTIONAL
    v = target - position
    if directional.any():
        v = np.where(directional[..., None], target, v)
    d2 = dot(v, v)
    dist = np.sqrt(d2)
    w = v / np.maximum(dist, 1e-30)[..., None]
    g = np.ones(d2.shape)  # G, without the receiver's cosine
    positional = ~directional
    if positional.any():
        falloff = 1.0 / np.maximum(np.maximum(d2 + lights.falloff_offset[li],
                                              lights.min_distance2[li]), 1e-30)
        g *= np.where(positional, falloff, 1.0)
        dist = np.where(positional, dist, np.inf)
    else:
        dist = np.full(g.shape, np.inf)
    oriented = kind == ORIENTED
    if oriented.any():
        factor = np.maximum(-dot(lights.normal[li], w), 0.0)
        tan_half = lights.spread_tan[li]
        if np.isfinite(tan_half).any():
            factor = factor * spread_attenuation(factor, tan_half, lights.spread_norm[li])
        g *= np.where(oriented, factor, 1.0)
    cos_half = lights.spot_cos_half[li]
    spot = cos_half > NO_SPOT
    if spot.any():
        local = np.einsum("...ij,...j->...i", lights.spot_to_local[li], -w)
        mask = spot_attenuation(local, cos_half, lights.spot_smooth[li])
        g *= np.where(spot, mask, 1.0)
    diffuse = g * np.maximum(dot(normal, w), 0.0)
    if wo is None:
        return diffuse, w, dist
    s1, s2 = lobe_terms(normal, wo, w, alpha)
    return np.stack(np.broadcast_arrays(diffuse, g * s1, g * s2), axis=-1), w, dist


def shading_terms(points: ShadingPoints, gi: np.ndarray, lights: LightPoints, li: np.ndarray):
    """pair_terms for gather points gi of `points` (any index array
    broadcastable against li) with as many lobes as the points have: terms
    (..., L), w, dist."""
    if points.lobes == 1:
        g, w, dist = pair_terms(points.position[gi], points.normal[gi], lights, li)
        return g[..., None], w, dist
    return pair_terms(points.position[gi], points.normal[gi], lights, li, points.wo[gi],
                      points.alpha[gi])
