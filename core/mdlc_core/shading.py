"""The unoccluded pair term S_j M_ji G_ji I_i for gather/light pairs.

Gather points are diffuse: M = albedo / pi * max(0, n . w_i). G is
1 / (d^2 + falloff_offset) for positional lights (times the emitter cosine
and spread for ORIENTED points, the spot mask for spots) and 1 for
DIRECTIONAL ones. The visibility V is traced separately by the caller.

Pairs are given by broadcasting: gather arrays of shape (..., 3) and a light
index array broadcastable against their leading shape: (P, 3) with (P,)
for a list of pairs, or (B, 1, 3) with (1, M) for every pair of B gather
points and M lights.
"""
from __future__ import annotations

import numpy as np

from .lights import DIRECTIONAL, NO_SPOT, ORIENTED, LightPoints


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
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


def pair_terms(position: np.ndarray, normal: np.ndarray, lights: LightPoints, li: np.ndarray):
    """Geometry of pairs: returns g (...), the scalar factor such that the
    pair's unoccluded value is S_j albedo / pi * I_li * g; w (..., 3), the
    unit direction to the light; dist (...), the distance to the light point
    (inf for DIRECTIONAL)."""
    kind = lights.kind[li]
    target = lights.position[li]
    directional = kind == DIRECTIONAL
    v = target - position
    if directional.any():
        v = np.where(directional[..., None], target, v)
    d2 = _dot(v, v)
    dist = np.sqrt(d2)
    w = v / np.maximum(dist, 1e-30)[..., None]
    g = np.maximum(_dot(normal, w), 0.0)
    positional = ~directional
    if positional.any():
        falloff = 1.0 / np.maximum(d2 + lights.falloff_offset[li], 1e-30)
        g *= np.where(positional, falloff, 1.0)
        dist = np.where(positional, dist, np.inf)
    else:
        dist = np.full(g.shape, np.inf)
    oriented = kind == ORIENTED
    if oriented.any():
        factor = np.maximum(-_dot(lights.normal[li], w), 0.0)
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
    return g, w, dist


def pair_values(position: np.ndarray, normal: np.ndarray, coefficient: np.ndarray,
                lights: LightPoints, li: np.ndarray):
    """Unoccluded contribution of a list of pairs.

    position, normal (P, 3): gather point of each pair; coefficient (P, 3):
    S_j * albedo / pi; li (P,): light point of each pair.
    Returns value (P, 3) (radiance contribution to the pixel, W/(m^2 sr)),
    w (P, 3) unit direction to the light, dist (P,) (inf for DIRECTIONAL).
    """
    g, w, dist = pair_terms(position, normal, lights, li)
    return coefficient * lights.intensity[li] * g[:, None], w, dist
