"""The GGX specular lobe of Principled materials (single scattering).

f(wi, wo) cos = D(h) G2(wi, wo) F(h . wo) / (4 n . wo), with alpha =
roughness^2 (Cycles), the height-correlated Smith G2 and Schlick's Fresnel
F = F0 + (1 - F0) k, k = (1 - h . wo)^5. The lobe is kept as two scalar
terms, s (1 - k) and s k with s = D G2 / (4 n . wo), so a light's RGB
contribution is F0 * s(1 - k) + s k: one term scaled by the material's F0
colour and one white.

Layering (Cycles' albedo scaling): the diffuse base under a dielectric
layer is scaled by 1 - E(n . wo), the layer's directional albedo, tabulated
here as E = F0 A(mu, alpha) + B(mu, alpha). Cycles' multiple-scattering
energy compensation of rough GGX is not modelled (rough specular is a little
darker than Cycles').
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..jit import inline, vectorize

ALPHA_MIN = 0.01  # roughness 0.1: sharper lobes are bounded and sampled as this
_TABLE = 32


@inline
def ggx_d(cos_h, alpha):
    """GGX normal distribution D for cos(angle(h, n)) (scalars)."""
    a2 = alpha * alpha
    t = cos_h * cos_h * (a2 - 1.0) + 1.0
    return a2 / (math.pi * max(t * t, 1e-300))


@inline
def smith_lambda(cos_t, alpha):
    c2 = min(max(cos_t * cos_t, 1e-12), 1.0)
    return 0.5 * (math.sqrt(1.0 + alpha * alpha * (1.0 - c2) / c2) - 1.0)


@vectorize("float64(float64, float64, float64)")
def smith_g2(cos_i, cos_o, alpha):
    """Height-correlated Smith masking-shadowing for cosines to the normal
    (a ufunc)."""
    return 1.0 / (1.0 + smith_lambda(cos_i, alpha) + smith_lambda(cos_o, alpha))


@inline
def lobe_terms(nx, ny, nz, ox, oy, oz, wx, wy, wz, alpha):
    """(s (1 - k), s k) for unit normal n, view wo and light direction w
    (scalars); zero where w is below the surface."""
    cos_i = nx * wx + ny * wy + nz * wz
    if cos_i <= 0.0:
        return 0.0, 0.0
    cos_o = max(nx * ox + ny * oy + nz * oz, 1e-6)
    hx, hy, hz = wx + ox, wy + oy, wz + oz
    hn = max(math.sqrt(hx * hx + hy * hy + hz * hz), 1e-30)
    hx, hy, hz = hx / hn, hy / hn, hz / hn
    cos_h = min(max(nx * hx + ny * hy + nz * hz, 0.0), 1.0)
    k = (1.0 - min(max(hx * ox + hy * oy + hz * oz, 0.0), 1.0)) ** 5
    g2 = 1.0 / (1.0 + smith_lambda(max(cos_i, 1e-6), alpha) + smith_lambda(cos_o, alpha))
    s = ggx_d(cos_h, alpha) * g2 / (4.0 * cos_o)
    return s * (1.0 - k), s * k


def reflect(wo, normal):
    """Mirror direction of wo about the normal (arrays (..., 3))."""
    return 2.0 * np.einsum("...i,...i->...", wo, normal)[..., None] * normal - wo


@inline
def max_d(cos_mirror_ub, alpha_lo, alpha_hi):
    """Bound of D over light directions whose cosine to the mirror direction
    is at most cos_mirror_ub and alpha in [alpha_lo, alpha_hi]: the angle
    from wi to the mirror direction is at most twice the half vector's
    angle to the normal (reflection about h is 2-Lipschitz in h), so
    cos(h, n) <= sqrt((1 + cos_mirror_ub) / 2); at a fixed angle theta, D
    is largest at alpha = tan(theta)."""
    cos_h = math.sqrt(0.5 * (1.0 + min(max(cos_mirror_ub, -1.0), 1.0)))
    tan_h = math.sqrt(max(1.0 - cos_h * cos_h, 0.0)) / max(cos_h, 1e-300)
    return ggx_d(cos_h, min(max(tan_h, alpha_lo), alpha_hi))


def max_k(cos_o):
    """Bound of Schlick's k = (1 - h . wo)^5 over light directions above the
    surface: angle(h, wo) = angle(wi, wo) / 2 <= (pi / 2 + theta_o) / 2."""
    theta = np.arccos(np.clip(cos_o, 0.0, 1.0))
    return (1.0 - np.cos(0.25 * np.pi + 0.5 * theta)) ** 5


@lru_cache(maxsize=1)
def _albedo_table():
    """A(mu, alpha), B(mu, alpha) on a regular grid in mu = n . wo and
    sqrt(alpha), by GGX half-vector sampling (fixed stratified pattern)."""
    mu = (np.arange(_TABLE) + 0.5) / _TABLE
    root = (np.arange(_TABLE) + 0.5) / _TABLE
    alpha = np.maximum(root ** 2, ALPHA_MIN)
    m = 32
    u1, u2 = np.meshgrid((np.arange(m) + 0.5) / m, (np.arange(m) + 0.5) / m, indexing="ij")
    u1, u2 = u1.ravel(), u2.ravel()
    a = alpha[None, :, None]
    cos_h = np.sqrt((1.0 - u1) / (1.0 + (a * a - 1.0) * u1))  # GGX D(h) cos(h) sampling
    sin_h = np.sqrt(np.maximum(0.0, 1.0 - cos_h ** 2))
    phi = 2.0 * np.pi * u2
    mu3 = mu[:, None, None]
    wo = np.stack(np.broadcast_arrays(np.sqrt(1.0 - mu3 ** 2), 0.0 * mu3, mu3), -1)
    h = np.stack(np.broadcast_arrays(sin_h * np.cos(phi), sin_h * np.sin(phi), cos_h), -1)
    h = np.broadcast_to(h, (_TABLE, _TABLE, m * m, 3))
    wo_h = np.einsum("...i,...i->...", np.broadcast_to(wo, h.shape), h)
    wi_z = 2.0 * wo_h * h[..., 2] - mu3
    ok = (wi_z > 0) & (wo_h > 0)
    g2 = smith_g2(np.maximum(wi_z, 1e-6), mu3, a)
    weight = np.where(ok, g2 * wo_h / (mu3 * np.maximum(cos_h, 1e-12)), 0.0)
    k = (1.0 - np.clip(wo_h, 0.0, 1.0)) ** 5
    return (weight * (1.0 - k)).mean(-1), (weight * k).mean(-1)


def albedo_tables():
    """The (A, B) tables (32 x 32, mu = n . wo by sqrt(alpha), cell centres)."""
    return _albedo_table()


def lobe_albedo(cos_o, alpha):
    """(A, B) (N,) of the lobe at n . wo = cos_o (N,) and roughness alpha
    (N,), bilinear in the table: its directional albedo is F0 A + white B."""
    a_tab, b_tab = _albedo_table()
    x = np.clip(cos_o * _TABLE - 0.5, 0, _TABLE - 1.0)
    y = np.clip(np.sqrt(alpha) * _TABLE - 0.5, 0, _TABLE - 1.0)
    x0, y0 = np.minimum(x.astype(int), _TABLE - 2), np.minimum(y.astype(int), _TABLE - 2)
    fx, fy = x - x0, y - y0

    def lerp(t):
        return ((t[x0, y0] * (1 - fy) + t[x0, y0 + 1] * fy) * (1 - fx)
                + (t[x0 + 1, y0] * (1 - fy) + t[x0 + 1, y0 + 1] * fy) * fx)
    return lerp(a_tab), lerp(b_tab)

