"""Conservative upper bounds of a pair of clusters (Lightcuts 2005, section
4.1, and Multidimensional Lightcuts 2006): over every gather point of a
gather-tree node and every light point of a light-tree node, the summed
contribution in luminance is at most G_ub x sum over lobes of lobe_ub x
(I_B . strength_A,l), with V_ub = 1. The diffuse lobe is bounded by the
normal cone's cosine, the GGX lobes by D over the mirror cone and alpha
range (bsdf/microfacet.max_d), 1 / (4 min n . wo) and the largest Schlick
factor. At volume points the diffuse lobe's cosine is the phase
function's ratio to isotropic (cuts/pair_terms.py), bounded by its value
at the largest cosine between the node's phase-axis cone and the
directions to the light box (it grows with the cosine for g >= 0), or by
its peak when the node's anisotropies differ; a light node's volume VPLs
(OMNI points with a phase lobe) the same way about their axes' cone.
Compiled (numba), shared by the cut kernel and the tests
(core/tests/test_lightcuts.py checks the bounds against brute force).

Every bound holds for every light position in the node's box and every
emission normal in its cone, so a cluster can never hide more light than
its bound. Angles are bounded with boxes: the largest cosine between a unit
axis and any vector in a box is found by expressing the box in a frame
whose z is the axis (the box's bounding box in that frame, from its centre
and half extents): with z_max its largest z and x_min^2, y_min^2 the
smallest squares over it, cos <= z_max / sqrt(x_min^2 + y_min^2 + z_max^2),
or 0 if z_max <= 0. Nodes are the namedtuples of cuts/arrays.py
(GatherNodes gt indexed by a, LightNodes lt indexed by b).
"""
from __future__ import annotations

import math

import numpy as np

from ..bsdf.microfacet import max_d
from ..jit import inline, jit
from ..lights.points import DIRECTIONAL, ORIENTED
from ..volume.media import phase_ratio
from .arrays import (N_CENTRE, N_CLAMP, N_CONE_COS, N_CONE_SIN, N_DIAGONAL, N_EMIT, N_FALLOFF,
                     N_HALF, N_INTENSITY, N_KIND, N_PHASE_LO)

BIG = 1e30  # an unbounded factor (a gather point inside a light box)


@inline
def max_cosine(f, cx, cy, cz, hx, hy, hz):
    """Upper bound of max(0, cos) between the axis f[2] of frame f (3, 3)
    and any vector in the box c +- h (bounds.py's box-in-a-frame bound)."""
    z = f[2, 0] * cx + f[2, 1] * cy + f[2, 2] * cz
    z += abs(f[2, 0]) * hx + abs(f[2, 1]) * hy + abs(f[2, 2]) * hz
    if z <= 0.0:
        return 0.0
    x = abs(f[0, 0] * cx + f[0, 1] * cy + f[0, 2] * cz)
    x -= abs(f[0, 0]) * hx + abs(f[0, 1]) * hy + abs(f[0, 2]) * hz
    y = abs(f[1, 0] * cx + f[1, 1] * cy + f[1, 2] * cz)
    y -= abs(f[1, 0]) * hx + abs(f[1, 1]) * hy + abs(f[1, 2]) * hz
    x, y = max(x, 0.0), max(y, 0.0)
    return z / math.sqrt(max(x * x + y * y + z * z, 1e-300))


@inline
def widen(cos_ub, cos_half, sin_half):
    """The bound of max(0, cos) once the angle theta bounded by cos_ub may
    shrink by up to a cone's half-angle h in [0, pi] (an axis anywhere in
    the cone), given cos h and sin h: 1 when theta <= h, else
    max(0, cos(theta - h)) = max(0, cos theta cos h + sin theta sin h)."""
    c = min(max(cos_ub, -1.0), 1.0)
    if c >= cos_half:
        return 1.0
    return max(c * cos_half + math.sqrt(1.0 - c * c) * sin_half, 0.0)


@inline
def phase_bound(cos_ub, g_lo, g_hi):
    """Bound of phase_ratio over cosines up to cos_ub (>= 0) and
    anisotropies |g| in [g_lo, g_hi]: its value at cos_ub for one g, else
    the peak of the largest."""
    if g_lo == g_hi:
        return phase_ratio(cos_ub, g_hi)
    return (1.0 + g_hi) / ((1.0 - g_hi) * (1.0 - g_hi))


@inline
def pair_bound(gt, a, lt, b):
    """Bound (luminance) of the pair (gather node a of GatherNodes gt, light
    node b of LightNodes lt)."""
    kind = lt.node[b, N_KIND]
    directional = kind == DIRECTIONAL
    cx, cy, cz = lt.node[b, N_CENTRE + 0], lt.node[b, N_CENTRE + 1], lt.node[b, N_CENTRE + 2]
    hx, hy, hz = lt.node[b, N_HALF + 0], lt.node[b, N_HALF + 1], lt.node[b, N_HALF + 2]
    if not directional:  # the Minkowski box light box - gather box
        cx -= gt.centre[a, 0]
        cy -= gt.centre[a, 1]
        cz -= gt.centre[a, 2]
        hx += gt.half[a, 0]
        hy += gt.half[a, 1]
        hz += gt.half[a, 2]
    cos_n = widen(max_cosine(gt.normal_frame[a], cx, cy, cz, hx, hy, hz), gt.normal_cos[a],
                  gt.normal_sin[a])
    volume = gt.phase_hi[a] >= 0.0
    if cos_n <= 0.0 and not volume:
        return 0.0
    g = 1.0
    if not directional:
        gx = max(abs(cx) - hx, 0.0)
        gy = max(abs(cy) - hy, 0.0)
        gz = max(abs(cz) - hz, 0.0)
        d2 = max(gx * gx + gy * gy + gz * gz + lt.node[b, N_FALLOFF], lt.node[b, N_CLAMP])
        g = min(1.0 / d2, BIG) if d2 > 0.0 else BIG
    if kind == ORIENTED:  # directions from the lights to the gather points
        c = max_cosine(lt.cone_frame[b], -cx, -cy, -cz, hx, hy, hz)
        g *= widen(c, lt.node[b, N_CONE_COS], lt.node[b, N_CONE_SIN]) * lt.node[b, N_EMIT]
    elif not directional and lt.node[b, N_EMIT] > 0.0:  # volume VPLs' phase lobes
        c = widen(max_cosine(lt.cone_frame[b], -cx, -cy, -cz, hx, hy, hz), lt.node[b, N_CONE_COS],
                  lt.node[b, N_CONE_SIN])
        g *= phase_bound(c, lt.node[b, N_PHASE_LO], lt.node[b, N_EMIT])
    ir, ig, ib = lt.node[b, N_INTENSITY + 0], lt.node[b, N_INTENSITY + 1], lt.node[b, N_INTENSITY + 2]
    w = gt.weight[a]
    first = cos_n if gt.surface[a] > 0 else 0.0
    if volume:
        first = max(first, phase_bound(cos_n, gt.phase_lo[a], gt.phase_hi[a]))
    m = first * (ir * w[0, 0] + ig * w[0, 1] + ib * w[0, 2])
    if gt.lobes == 3 and gt.spec_scale[a] > 0.0:  # (0: no specular strength in the node)
        cos_m = widen(max_cosine(gt.mirror_frame[a], cx, cy, cz, hx, hy, hz), gt.mirror_cos[a],
                      gt.mirror_sin[a])
        d = max_d(cos_m, gt.alpha_lo[a], gt.alpha_hi[a]) * gt.spec_scale[a]
        m += d * ((ir * w[1, 0] + ig * w[1, 1] + ib * w[1, 2])
                  + gt.k_max[a] * (ir * w[2, 0] + ig * w[2, 1] + ib * w[2, 2]))
    return g * m


@inline
def gather_is_wider(gt, a, lt, b):
    """Which side of a pair to split: True where the gather cluster subtends
    the larger angle (its box seen from the light box plus its normal and
    mirror cones) than the light cluster seen from it."""
    light_diag, gather_diag = lt.node[b, N_DIAGONAL], gt.diagonal[a]
    dx = lt.node[b, N_CENTRE + 0] - gt.centre[a, 0]
    dy = lt.node[b, N_CENTRE + 1] - gt.centre[a, 1]
    dz = lt.node[b, N_CENTRE + 2] - gt.centre[a, 2]
    dist = max(math.sqrt(dx * dx + dy * dy + dz * dz),
               0.5 * (light_diag + gather_diag) + 1e-12)
    cone = gt.normal_half[a]
    if gt.lobes == 3:
        cone += gt.mirror_half[a]
    if lt.node[b, N_KIND] == DIRECTIONAL:
        return cone > light_diag
    return gather_diag / dist + cone > light_diag / dist


@jit
def _pair_bounds(gt, a, lt, b, out):
    for k in range(len(a)):
        out[k] = pair_bound(gt, a[k], lt, b[k])


def pair_bounds(gt, a: np.ndarray, lt, b: np.ndarray) -> np.ndarray:
    """pair_bound of the pairs (a[k], b[k]) (K,)."""
    out = np.zeros(len(a))
    _pair_bounds(gt, np.ascontiguousarray(a, np.int64), lt, np.ascontiguousarray(b, np.int64),
                 out)
    return out
