"""Materials as lobe weights: the closures a shader program outputs
(shading/) become these per-point weights of the diffuse and specular
lobes the pair terms read."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


DEFAULT_SPECULAR = 0.04  # Principled defaults: IOR 1.5, Specular IOR Level 0.5
SHARP_ROUGHNESS = 0.05  # below it a mirror or glass is perfectly specular
ROUGH, MIRROR, GLASS = 0, 1, 2  # MaterialTable.kind


@dataclass
class SurfaceLobes:
    """Lobe weights at N surface points: diffuse (N, 3) reflectance of the
    Lambertian base (already scaled by what the specular layer reflects);
    f0 (N, 3) and white (N,) weight the specular terms s(1 - k) and s k
    (microfacet.lobe_terms); alpha (N,) GGX roughness; glossy (N,) bool,
    whether the point has a specular lobe at all; glossy_color (N, 3) the
    specular lobe's directional albedo, F0 A + white B (Cycles' Glossy
    Color)."""
    diffuse: np.ndarray
    f0: np.ndarray
    white: np.ndarray
    alpha: np.ndarray
    glossy: np.ndarray
    glossy_color: np.ndarray
