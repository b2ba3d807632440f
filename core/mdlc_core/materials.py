"""Material evaluation at surface hits: diffuse (Lambertian) reflectance and
emitted radiance."""
from __future__ import annotations

import numpy as np

from . import textures
from .scene import Scene


class MaterialTable:
    """Per-material constants as arrays, indexed by global material id.
    Id -1 (no material) is Blender's default grey (0.8)."""

    def __init__(self, scene: Scene):
        self.scene = scene
        colors = [m.base_color for m in scene.materials] + [np.full(3, 0.8)]
        self.base_color = np.asarray(colors, np.float64).reshape(-1, 3)
        self.texture = np.array([m.texture for m in scene.materials] + [-1], np.int64)
        emission = [m.emission for m in scene.materials] + [np.zeros(3)]
        self.emission = np.asarray(emission, np.float64).reshape(-1, 3)

    def emitted(self, material: np.ndarray) -> np.ndarray:
        """Emitted radiance (N, 3) for material ids (N,)."""
        return self.emission[np.where(material < 0, len(self.emission) - 1, material)]

    def albedo(self, material: np.ndarray, uv: np.ndarray) -> np.ndarray:
        """Diffuse reflectance (N, 3) for material ids (N,) at uv (N, 2)."""
        mat = np.where(material < 0, len(self.base_color) - 1, material)
        out = self.base_color[mat].copy()
        tex = self.texture[mat]
        for t in np.unique(tex[tex >= 0]):
            sel = tex == t
            out[sel] *= textures.sample(self.scene.textures[t], uv[sel])
        return out
