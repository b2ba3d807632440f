"""The unoccluded pair term S_j M_ji G_ji I_i of gather/light pairs and the
shadow ray that finds V_ji, compiled (numba) and shared by the cut kernel,
the exact sum and the tests.

M is a sum of lobes, each a scalar term u_l times an RGB weight of the
gather point (ShadingPoints.coefficient): the diffuse lobe max(0, n . w_i)
with weight S_j albedo / pi and, for glossy points, the GGX terms s(1 - k)
and s k with weights S_j F0 and S_j white (bsdf/microfacet.py). G is
1 / max(d^2 + falloff_offset, min_distance2) for positional lights (times
the emitter cosine and spread for ORIENTED points, the spot mask for
spots; for an OMNI volume VPL its phase lobe, volume/media.phase_ratio
about its axis) and 1 for DIRECTIONAL ones. At a volume point (GatherPoints.volume)
the diffuse lobe's max(0, n . w_i) becomes the phase function's ratio to
isotropic about its phase axis (volume/media.phase_ratio; the weight then
holds S_j sigma_s T / (pdf 4 pi)) and the specular lobes are zero.

Gather points and light points are the namedtuples of cuts/arrays.py
(GatherPoints, LightArrays), indexed by j and i.
"""
from __future__ import annotations

import math

import numpy as np

from ..bsdf.microfacet import lobe_terms
from ..jit import inline, jit, vectorize
from ..lights.points import DIRECTIONAL, NO_SPOT, ORIENTED
from ..volume.media import phase_ratio
from .arrays import (L_BOUNCE, L_FALLOFF, L_KIND, L_MIN_D2, L_NORMAL, L_PHASE_G, L_POSITION, L_SPOT_COS,
                     L_SPOT_SMOOTH, L_SPREAD_NORM, L_SPREAD_TAN, L_TIME)


@inline
def dot3(ax, ay, az, bx, by, bz):
    return ax * bx + ay * by + az * bz


@inline
def smoothstep(t):
    t = min(max(t, 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t)


@inline
def spot_mask(lx, ly, lz, cos_half, smooth):
    """Cycles' spot_light_attenuation for the direction (lx, ly, lz) from the
    light to the point in the light's (scaled) local frame, cone along -Z;
    smooth = inf is a hard edge."""
    z = -lz / max(math.sqrt(lx * lx + ly * ly + lz * lz), 1e-30)
    hard = not smooth < math.inf  # (isfinite would raise the invalid flag on inf)
    # Both branches stay finite: the compiler may evaluate both.
    soft = smoothstep((z - cos_half) * (0.0 if hard else smooth))
    edge = 1.0 if z > cos_half else 0.0
    return edge if hard else soft


@inline
def spread_factor(cos_emit, tan_half, norm):
    """Area-light spread attenuation max((tan h - tan theta) norm, 0); 1
    for a Lambertian emitter (tan_half = inf)."""
    lambertian = not tan_half < math.inf
    c = max(cos_emit, 1e-12)
    tan_t = math.sqrt(max(0.0, 1.0 - c * c)) / c
    factor = max(((0.0 if lambertian else tan_half) - tan_t) * norm, 0.0)
    return 1.0 if lambertian else factor


@vectorize("float64(float64, float64, float64, float64, float64)")
def _spot_ufunc(lx, ly, lz, cos_half, smooth):
    return spot_mask(lx, ly, lz, cos_half, smooth)


def spot_attenuation(local: np.ndarray, cos_half, smooth) -> np.ndarray:
    """spot_mask over arrays: local (..., 3) directions from the light."""
    return _spot_ufunc(local[..., 0], local[..., 1], local[..., 2], cos_half, smooth)


@vectorize("float64(float64, float64, float64)")
def spread_attenuation(cos_emit, tan_half, norm):
    """spread_factor over arrays (a ufunc)."""
    return spread_factor(cos_emit, tan_half, norm)


@inline
def pair_counts(gp, j, lp, i):
    """Whether light point i lights gather point j at all: it exists at the
    point's time instant (or always), and its light has made no more
    bounces than the point admits (GatherPoints.bounce_limit)."""
    t = lp.point[i, L_TIME]
    return (t < 0 or t == gp.time[j]) and lp.point[i, L_BOUNCE] <= gp.bounce_limit[j]


@inline
def pair_term(gp, j, lp, i, lobes, u):
    """Unoccluded terms u[:lobes] of the pair (gather point j of
    GatherPoints gp, light point i of LightArrays lp). Returns the unit
    direction to the light and its distance (inf: directional)."""
    px, py, pz = gp.position[j, 0], gp.position[j, 1], gp.position[j, 2]
    nx, ny, nz = gp.normal[j, 0], gp.normal[j, 1], gp.normal[j, 2]
    kind = lp.point[i, L_KIND]
    tx, ty, tz = lp.point[i, L_POSITION + 0], lp.point[i, L_POSITION + 1], lp.point[i, L_POSITION + 2]
    if kind == DIRECTIONAL:
        vx, vy, vz = tx, ty, tz
    else:
        vx, vy, vz = tx - px, ty - py, tz - pz
    d2 = vx * vx + vy * vy + vz * vz
    dist = math.sqrt(d2)
    inv = 1.0 / max(dist, 1e-30)
    wx, wy, wz = vx * inv, vy * inv, vz * inv
    g = 1.0
    if kind == DIRECTIONAL:
        dist = math.inf
    else:
        g = 1.0 / max(max(d2 + lp.point[i, L_FALLOFF], lp.point[i, L_MIN_D2]), 1e-30)
    if kind == ORIENTED:
        f = max(-dot3(lp.point[i, L_NORMAL + 0], lp.point[i, L_NORMAL + 1], lp.point[i, L_NORMAL + 2], wx, wy, wz), 0.0)
        g *= f * spread_factor(f, lp.point[i, L_SPREAD_TAN], lp.point[i, L_SPREAD_NORM])
    elif lp.point[i, L_PHASE_G] > 0.0:  # a volume VPL's lobe about its axis
        c = -dot3(lp.point[i, L_NORMAL + 0], lp.point[i, L_NORMAL + 1], lp.point[i, L_NORMAL + 2],
                  wx, wy, wz)
        g *= phase_ratio(c, lp.point[i, L_PHASE_G])
    cos_half = lp.point[i, L_SPOT_COS]
    if cos_half > NO_SPOT:
        m = lp.spot_to_local[i]
        lx = -(m[0, 0] * wx + m[0, 1] * wy + m[0, 2] * wz)
        ly = -(m[1, 0] * wx + m[1, 1] * wy + m[1, 2] * wz)
        lz = -(m[2, 0] * wx + m[2, 1] * wy + m[2, 2] * wz)
        g *= spot_mask(lx, ly, lz, cos_half, lp.point[i, L_SPOT_SMOOTH])
    if gp.volume[j]:
        u[0] = g * phase_ratio(dot3(nx, ny, nz, wx, wy, wz), gp.phase_g[j])
        for lobe in range(1, lobes):
            u[lobe] = 0.0
    else:
        u[0] = g * max(dot3(nx, ny, nz, wx, wy, wz), 0.0)
    if lobes == 3 and not gp.volume[j]:
        s1, s2 = lobe_terms(nx, ny, nz, gp.wo[j, 0], gp.wo[j, 1], gp.wo[j, 2], wx, wy, wz,
                            gp.alpha[j])
        u[1] = g * s1
        u[2] = g * s2
    return wx, wy, wz, dist


@inline
def shadow_ray(gp, j, wx, wy, wz, dist, lp, i):
    """The shadow ray of gather point j towards light point i seen in unit
    direction w at distance dist (inf: directional): it leaves off the
    surface on the side it goes to (trace/tracer.py's offset_origins), from
    the round surface near the terminator of smooth-shaded triangles
    (trace/shadow.py: Cycles' shadow_ray_offset, where the origin moves by
    the point's terminator offset times clamp(2 - (NgL + NL) / cutoff) when
    NL < cutoff, else clamp(1 - NgL / cutoff), unless the light is behind
    the shading normal), and is aimed at the light point, stopping just
    short of it. Returns origin, unit direction and tmax (7 floats; tmax
    3e38 for directional lights, Embree wants it finite)."""
    px, py, pz = gp.position[j, 0], gp.position[j, 1], gp.position[j, 2]
    sx, sy, sz = gp.steps[j, 0], gp.steps[j, 1], gp.steps[j, 2]
    ngl = dot3(gp.geometric_normal[j, 0], gp.geometric_normal[j, 1], gp.geometric_normal[j, 2],
               wx, wy, wz)
    if ngl >= 0.0:
        ox, oy, oz = px + sx, py + sy, pz + sz
    else:
        ox, oy, oz = px - sx, py - sy, pz - sz
    cutoff = gp.cutoff[j]
    if cutoff > 0.0:
        nl = dot3(gp.normal[j, 0], gp.normal[j, 1], gp.normal[j, 2], wx, wy, wz)
        if nl < cutoff:
            amount = min(max(2.0 - (ngl + nl) / cutoff, 0.0), 1.0)
        else:
            amount = min(max(1.0 - ngl / cutoff, 0.0), 1.0)
        if amount > 0.0 and nl >= 0.0:
            ox = px + amount * gp.terminator[j, 0] + sx
            oy = py + amount * gp.terminator[j, 1] + sy
            oz = pz + amount * gp.terminator[j, 2] + sz
    if not dist < math.inf:
        return ox, oy, oz, wx, wy, wz, 3.0e38
    vx = lp.point[i, L_POSITION + 0] - ox
    vy = lp.point[i, L_POSITION + 1] - oy
    vz = lp.point[i, L_POSITION + 2] - oz
    d = math.sqrt(vx * vx + vy * vy + vz * vz)
    inv = 1.0 / max(d, 1e-30)
    return ox, oy, oz, vx * inv, vy * inv, vz * inv, d * (1.0 - 1e-6) - 1e-6


@jit
def _pair_terms(gp, j, lp, i, lobes, u, w, dist):
    for k in range(len(j)):
        w[k, 0], w[k, 1], w[k, 2], dist[k] = pair_term(gp, j[k], lp, i[k], lobes, u[k])


def pair_terms(gp, j: np.ndarray, lp, i: np.ndarray, lobes: int):
    """pair_term for the pairs (j[k], i[k]): u (K, lobes), w (K, 3), dist (K,)."""
    j, i = np.ascontiguousarray(j, np.int64), np.ascontiguousarray(i, np.int64)
    u, w, dist = np.zeros((len(j), lobes)), np.zeros((len(j), 3)), np.zeros(len(j))
    _pair_terms(gp, j, lp, i, lobes, u, w, dist)
    return u, w, dist
