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
from ..scene import DensityGrid, Mesh, Scene
from ..trace.geometry import Geometry
from .walk import MediaArrays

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
    emission W/(m^3 sr); per unit density for a grid medium), anisotropy
    (K,); emission_even (K,) bool, a grid medium emitting evenly where its
    density is above 0 (Medium.emission_by_density False); world: the
    medium filling all space (-1: none); row_medium (T,)
    int32 the medium each geometry row bounds (-1: none); grids (K,) the
    DensityGrid of each medium (None: homogeneous)."""
    extinction: np.ndarray
    scattering: np.ndarray
    emission: np.ndarray
    anisotropy: np.ndarray
    emission_even: np.ndarray
    world: int
    row_medium: np.ndarray
    grids: list

    def kernel_arrays(self) -> MediaArrays:
        """The table as walk.py reads it: the grids' voxels concatenated."""
        grids = [(m, g) for m, g in enumerate(self.grids) if g is not None]
        grid_of = np.full(len(self.grids), -1, np.int64)
        dims = np.zeros((max(1, len(grids)), 3), np.int64)
        xform = np.zeros((max(1, len(grids)), 3, 4))
        offset = np.zeros(max(1, len(grids)), np.int64)
        chunks, at = [], 0
        for k, (m, g) in enumerate(grids):
            grid_of[m] = k
            values = np.ascontiguousarray(g.values, np.float32)
            dims[k], xform[k], offset[k] = values.shape, g.world_to_index[:3, :4], at
            chunks.append(values.reshape(-1))
            at += values.size
        values = np.concatenate(chunks) if chunks else np.zeros(1, np.float32)
        values = np.maximum(np.nan_to_num(values, nan=0.0, posinf=0.0), 0.0)
        return MediaArrays(self.extinction, self.scattering, np.ascontiguousarray(self.anisotropy),
                           self.emission, np.ascontiguousarray(self.emission_even, np.bool_),
                           int(self.world), grid_of, offset, dims, xform,
                           values.astype(np.float32))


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
    grids = [_grid(m.density) for m in scene.media]
    return MediaTable(np.ascontiguousarray(scattering + absorption), scattering, emission,
                      np.asarray(g, np.float64),
                      np.array([not m.emission_by_density for m in scene.media], bool), int(world),
                      np.ascontiguousarray(row_medium, np.int32), grids)


def _grid(grid: DensityGrid | None) -> DensityGrid | None:
    """A usable grid or None (no voxels, or a transform that is not finite
    and invertible)."""
    if grid is None or np.asarray(grid.values).size == 0:
        return None
    m = np.asarray(grid.world_to_index, np.float64)
    if m.shape != (4, 4) or not np.isfinite(m).all() or abs(np.linalg.det(m[:3, :3])) < 1e-30:
        return None
    return DensityGrid(np.asarray(grid.values, np.float32), m)


def grid_box(grid: DensityGrid, name: str = "grid") -> Mesh:
    """A closed box mesh (world space, outward normals) around the grid's
    voxels, the boundary of its medium."""
    n = np.asarray(grid.values.shape, np.float64)
    corners = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], np.float64)
    index = -0.5 + corners * n
    to_world = np.linalg.inv(np.asarray(grid.world_to_index, np.float64))
    p = (np.c_[index, np.ones(8)] @ to_world.T)[:, :3]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))], np.int32)
    if np.linalg.det(to_world[:3, :3]) < 0:
        tris = tris[:, ::-1].copy()
    e1, e2 = p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]]
    normal = np.cross(e1, e2)
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-30)
    return Mesh(name, p.astype(np.float32), tris,
                np.repeat(normal[:, None], 3, axis=1).astype(np.float32),
                np.zeros(len(tris), np.int32))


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
