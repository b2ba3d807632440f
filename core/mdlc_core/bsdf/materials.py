"""Material evaluation at surface hits: the weights of the diffuse and
specular lobes, and emitted radiance."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scene import LUMINANCE, Scene
from . import textures
from .microfacet import ALPHA_MIN, lobe_albedo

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


class MaterialTable:
    """Per-material constants as arrays, indexed by global material id.
    Id -1 (no material) is Blender's default: Principled, grey 0.8."""

    def __init__(self, scene: Scene):
        self.scene = scene
        mats = scene.materials
        self.base_color = np.asarray([m.base_color for m in mats] + [np.full(3, 0.8)],
                                     np.float64).reshape(-1, 3)
        self.texture = np.array([m.texture for m in mats] + [-1], np.int64)
        self.emission = np.asarray([m.emission for m in mats] + [np.zeros(3)],
                                   np.float64).reshape(-1, 3)
        self.metallic = np.clip([m.metallic for m in mats] + [0.0], 0.0, 1.0)
        rough = np.clip([m.roughness for m in mats] + [0.5], 0.0, 1.0)
        self.alpha = np.maximum(rough ** 2, ALPHA_MIN)
        self.specular = np.clip([m.specular for m in mats] + [DEFAULT_SPECULAR], 0.0, 1.0)
        self.tint = np.asarray([m.specular_tint for m in mats] + [np.ones(3)],
                               np.float64).reshape(-1, 3)
        self.has_glossy = bool(((self.specular > 0) | (self.metallic > 0)).any())
        sharp = rough < SHARP_ROUGHNESS
        transmission = np.array([m.transmission for m in mats] + [0.0])
        self.kind = np.select([sharp & (transmission >= 1.0), sharp & (self.metallic >= 1.0)],
                              [GLASS, MIRROR], ROUGH).astype(np.int8)
        self.ior = np.maximum(np.array([m.ior for m in mats] + [1.5], np.float64), 1e-3)

    def _index(self, material: np.ndarray) -> np.ndarray:
        return np.where(material < 0, len(self.base_color) - 1, material)

    def specular_kind(self, material: np.ndarray) -> np.ndarray:
        """ROUGH, MIRROR or GLASS (N,) for material ids (N,)."""
        return self.kind[self._index(material)]

    @property
    def has_specular(self) -> bool:
        return bool((self.kind != ROUGH).any())

    def emitted(self, material: np.ndarray) -> np.ndarray:
        """Emitted radiance (N, 3) for material ids (N,)."""
        return self.emission[self._index(material)]

    def albedo(self, material: np.ndarray, uv: np.ndarray) -> np.ndarray:
        """Base colour (N, 3) for material ids (N,) at uv (N, 2)."""
        mat = self._index(material)
        out = self.base_color[mat].copy()
        tex = self.texture[mat]
        for t in np.unique(tex[tex >= 0]):
            sel = tex == t
            out[sel] *= textures.sample(self.scene.textures[t], uv[sel])
        return out

    def lobes(self, material: np.ndarray, uv: np.ndarray, cos_o: np.ndarray) -> SurfaceLobes:
        """Lobe weights for material ids (N,) at uv (N, 2), seen at cos_o =
        n . wo (N,). Metals: F0 = base colour, no diffuse; dielectrics: F0 =
        specular x tint over a base scaled by 1 - E(cos_o)."""
        mat = self._index(material)
        base = self.albedo(material, uv)
        metal = self.metallic[mat][:, None]
        spec = self.specular[mat]
        alpha = self.alpha[mat]
        f0_dielectric = spec[:, None] * self.tint[mat]
        a, b = lobe_albedo(cos_o, alpha)
        layer = np.clip((f0_dielectric @ LUMINANCE) * a + b, 0.0, 1.0)
        layer = np.where(spec > 0, layer, 0.0)[:, None]
        diffuse = (1.0 - metal) * base * (1.0 - layer)
        f0 = (1.0 - metal) * f0_dielectric + metal * base
        white = (1.0 - metal[:, 0]) * (spec > 0) + metal[:, 0]
        # Mirrors and glass reflect nothing into the light sum: eye rays
        # continue through them (gather/eye.py) and light paths end there.
        rough = (self.kind[mat] == ROUGH)[:, None]
        diffuse, f0, white = diffuse * rough, f0 * rough, white * rough[:, 0]
        return SurfaceLobes(diffuse, f0, white, alpha, white > 0,
                            f0 * a[:, None] + (white * b)[:, None])
