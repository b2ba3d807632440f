"""Media as the kernels read them, and the Henyey-Greenstein phase function.

A scene's media are homogeneous (scene.Medium). Each geometry row bounds
the medium of its material (row_medium, -1: none); a medium fills the
inside of its closed meshes (outward normals, Blender's winding), nested
and overlapping media add their coefficients, and the world medium fills
all space. Coefficients are RGB in 1/m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..jit import inline
from ..scene import Mesh, Scene
from ..trace.geometry import Geometry

MAX_ANISOTROPY = 0.999  # Cycles clamps |g| below 1 - 1e-3


@inline
def phase_ratio(cos_theta, g):
    """4 pi x the Henyey-Greenstein phase function at cos_theta between the
    light's direction of travel and the scattered direction, anisotropy g:
    1 for an isotropic medium, (1 + g) / (1 - g)^2 at most (cos_theta = 1,
    g >= 0)."""
    d = 1.0 + g * g - 2.0 * g * cos_theta
    return (1.0 - g * g) / (d * math.sqrt(max(d, 1e-300)))


@dataclass
class MediaTable:
    """K media as arrays: extinction, scattering, emission (K, 3) (1/m;
    emission W/(m^3 sr)), anisotropy (K,); world: the medium filling all
    space (-1: none); row_medium (T,) int32 the medium each geometry row
    bounds (-1: none)."""
    extinction: np.ndarray
    scattering: np.ndarray
    emission: np.ndarray
    anisotropy: np.ndarray
    world: int
    row_medium: np.ndarray

    @property
    def bounded(self) -> bool:
        """Whether some medium fills closed meshes (rays walk boundaries)."""
        return bool((self.row_medium >= 0).any())

    @property
    def world_extinction(self) -> np.ndarray:
        return self.extinction[self.world] if self.world >= 0 else np.zeros(3)


MAX_COEFFICIENT = 1e6  # 1/m: denser media are opaque at any scale a scene has


def _coefficient(value) -> np.ndarray:
    """An RGB coefficient as the kernels take it: NaN and negative values 0,
    at most MAX_COEFFICIENT."""
    v = np.nan_to_num(np.asarray(value, np.float64), nan=0.0, posinf=MAX_COEFFICIENT)
    return np.clip(v, 0.0, MAX_COEFFICIENT)


def media_table(scene: Scene, geometry: Geometry) -> MediaTable | None:
    """The scene's media, None when it has none that any ray meets (no
    world medium, no material with a volume on a triangle)."""
    if not scene.media:
        return None
    volume = np.array([m.volume if 0 <= m.volume < len(scene.media) else -1
                       for m in scene.materials] + [-1], np.int32)
    mat = np.where(geometry.tri_material < 0, len(volume) - 1, geometry.tri_material)
    row_medium = volume[mat] if len(mat) else np.zeros(0, np.int32)
    world = scene.world_medium if 0 <= scene.world_medium < len(scene.media) else -1
    if world < 0 and not (row_medium >= 0).any():
        return None
    scattering = np.array([_coefficient(m.scattering) for m in scene.media]).reshape(-1, 3)
    absorption = np.array([_coefficient(m.absorption) for m in scene.media]).reshape(-1, 3)
    emission = np.array([_coefficient(m.emission) for m in scene.media]).reshape(-1, 3)
    g = np.clip(np.nan_to_num([m.anisotropy for m in scene.media]), -MAX_ANISOTROPY,
                MAX_ANISOTROPY)
    return MediaTable(np.ascontiguousarray(scattering + absorption), scattering, emission,
                      np.asarray(g, np.float64), int(world),
                      np.ascontiguousarray(row_medium, np.int32))


def is_closed(mesh: Mesh) -> bool:
    """Whether every edge of the mesh (vertices welded by position) borders
    exactly two triangles: a closed surface, whose inside a medium fills."""
    if mesh.triangle_count == 0:
        return False
    _, weld = np.unique(np.round(np.asarray(mesh.positions, np.float64), 6), axis=0,
                        return_inverse=True)
    tri = weld.reshape(-1)[mesh.triangles]
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    edges = edges[edges[:, 0] != edges[:, 1]]
    _, count = np.unique(edges, axis=0, return_counts=True)
    return bool((count == 2).all())
