"""The unoccluded pair term S_j M_ji G_ji I_i for gather/light pairs.

Gather points are diffuse: M = albedo / pi * max(0, n . w_i). G is
1 / (d^2 + falloff_offset) for positional lights (times the emitter cosine
and spread for ORIENTED points, the spot mask for spots) and 1 for
DIRECTIONAL ones. The visibility V is traced separately by the caller.
"""
from __future__ import annotations

import numpy as np

from .lights import DIRECTIONAL, NO_SPOT, ORIENTED, LightPoints


def _smoothstep(t: np.ndarray) -> np.ndarray:
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def spot_attenuation(local: np.ndarray, cos_half, smooth) -> np.ndarray:
    """Cycles' spot_light_attenuation: `local` are directions from the light to
    the shaded points in the light's (scaled) local frame, cone along -Z."""
    z = -local[:, 2] / np.maximum(np.linalg.norm(local, axis=1), 1e-30)
    hard = ~np.isfinite(smooth)
    return np.where(hard, (z > cos_half).astype(np.float64),
                    _smoothstep((z - cos_half) * np.where(hard, 0.0, smooth)))


def spot_mask(lights: LightPoints, li: np.ndarray, to_point: np.ndarray) -> np.ndarray:
    """Cycles' spot attenuation for pairs (1 where the light has no cone).
    to_point: unit directions from the light point to the gather point."""
    mask = np.ones(len(li))
    spot = lights.spot_cos_half[li] > NO_SPOT
    if spot.any():
        s = li[spot]
        local = np.einsum("nij,nj->ni", lights.spot_to_local[s], to_point[spot])
        mask[spot] = spot_attenuation(local, lights.spot_cos_half[s], lights.spot_smooth[s])
    return mask


def spread_factor(lights: LightPoints, li: np.ndarray, cos_emit: np.ndarray) -> np.ndarray:
    """Area-light spread attenuation (1 for Lambertian emitters)."""
    out = np.ones(len(li))
    sel = np.isfinite(lights.spread_tan[li])
    if sel.any():
        c = np.maximum(cos_emit[sel], 1e-12)
        tan_t = np.sqrt(np.maximum(0.0, 1.0 - c * c)) / c
        s = li[sel]
        out[sel] = np.maximum((lights.spread_tan[s] - tan_t) * lights.spread_norm[s], 0.0)
    return out


def pair_values(position: np.ndarray, normal: np.ndarray, coefficient: np.ndarray,
                lights: LightPoints, li: np.ndarray):
    """Unoccluded contribution of pairs.

    position, normal (P, 3): gather point of each pair; coefficient (P, 3):
    S_j * albedo / pi; li (P,): light point of each pair.
    Returns value (P, 3) (radiance contribution to the pixel, W/(m^2 sr)),
    w (P, 3) unit direction to the light, dist (P,) (inf for DIRECTIONAL).
    """
    kind = lights.kind[li]
    directional = kind == DIRECTIONAL
    v = lights.position[li] - position
    v[directional] = lights.position[li[directional]]
    d2 = np.einsum("ij,ij->i", v, v)
    dist = np.sqrt(d2)
    w = v / np.maximum(dist, 1e-30)[:, None]
    dist[directional] = np.inf
    g = np.where(directional, 1.0, 1.0 / np.maximum(d2 + lights.falloff_offset[li], 1e-30))
    g *= np.maximum(np.einsum("ij,ij->i", normal, w), 0.0)
    oriented = kind == ORIENTED
    if oriented.any():
        lo = li[oriented]
        cos_emit = np.maximum(-np.einsum("ij,ij->i", lights.normal[lo], w[oriented]), 0.0)
        g[oriented] *= cos_emit * spread_factor(lights, lo, cos_emit)
    g *= spot_mask(lights, li, -w)
    return coefficient * lights.intensity[li] * g[:, None], w, dist
