"""The world background: a uniform colour or an equirectangular environment
map (Blender's Environment Texture), as directional light points and as the
radiance eye rays see when they miss.

Equirectangular convention (Cycles' direction_to_equirectangular): for a
unit direction d, u = (atan2(d.y, d.x) - pi) / (-2 pi), v = 1 - acos(d.z) / pi;
texture rows are bottom-up, so v = 1 is the zenith.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bsdf import textures
from ..sampling import fibonacci_sphere, rng, stable_seed, stratified_square
from ..scene import LUMINANCE, Scene
from ..settings import LightSampling
from .points import DIRECTIONAL, LightPoints, make_points

WORLD_SOURCE = -2  # LightPoints.source of the world's directional points


def direction_to_uv(d: np.ndarray) -> np.ndarray:
    u = (np.arctan2(d[:, 1], d[:, 0]) - np.pi) / (-2.0 * np.pi)
    v = 1.0 - np.arccos(np.clip(d[:, 2], -1.0, 1.0)) / np.pi
    return np.stack([u % 1.0, v], axis=1)


def uv_to_direction(uv: np.ndarray) -> np.ndarray:
    phi = np.pi - 2.0 * np.pi * uv[:, 0]
    theta = np.pi * (1.0 - uv[:, 1])
    s = np.sin(theta)
    return np.stack([s * np.cos(phi), s * np.sin(phi), np.cos(theta)], axis=1)


def background(scene: Scene, directions: np.ndarray) -> np.ndarray:
    """World radiance (N, 3) seen along unit directions (N, 3)."""
    color = np.asarray(scene.world_color, np.float64)
    if scene.world_texture is None:
        return np.broadcast_to(color, directions.shape).copy()
    return textures.sample(scene.world_texture, direction_to_uv(directions)) * color


UNIFORM_GRID = (64, 128)  # rows, columns of the grid a uniform colour is guided on


@dataclass
class WorldGrid:
    """The world as an equirectangular grid to sample: RGB radiance (h, w, 3)
    (W / m^2 / sr), solid angle per row (h,) sr and the weight (h, w) each
    pixel is chosen in proportion to; rows bottom-up (row 0 at the nadir)."""
    pixels: np.ndarray
    solid_angle: np.ndarray
    weight: np.ndarray


def world_grid(scene: Scene, guide=None) -> WorldGrid | None:
    """The grid world_light_points samples: weight luminance x solid angle,
    or `guide(that weight (h, w), solid angle per row)` (lights/importance.py:
    the part the camera's surfaces see). None for a black world, and for a
    uniform colour without a guide (sampled evenly over the sphere; guided,
    it is a UNIFORM_GRID)."""
    color = np.asarray(scene.world_color, np.float64)
    if not np.any(color > 0):
        return None
    if scene.world_texture is None:
        if guide is None:
            return None
        pixels = np.broadcast_to(color, UNIFORM_GRID + (3,))
    else:
        pixels = scene.world_texture.pixels.astype(np.float64) * color
    h, w = pixels.shape[:2]
    z = -np.cos(np.pi * np.arange(h + 1) / h)  # cos(theta) at row edges, nadir first
    solid_angle = (z[1:] - z[:-1]) * (2.0 * np.pi / w)
    weight = np.maximum(pixels @ LUMINANCE, 0.0) * solid_angle[:, None]
    if guide is not None:
        weight = guide(weight, solid_angle)
    return WorldGrid(pixels, solid_angle, weight)


def pixel_directions(rows: np.ndarray, cols: np.ndarray, u: np.ndarray, h: int,
                     w: int) -> np.ndarray:
    """Unit directions uniform in solid angle over grid pixels (rows, cols)
    for uniforms u (N, 2)."""
    z0 = -np.cos(np.pi * rows / h)
    z1 = -np.cos(np.pi * (rows + 1) / h)
    z = z0 + u[:, 1] * (z1 - z0)
    v = 1.0 - np.arccos(np.clip(z, -1.0, 1.0)) / np.pi
    return uv_to_direction(np.stack([(cols + u[:, 0]) / w, v], axis=1))


def world_light_points(scene: Scene, sampling: LightSampling,
                       grid: WorldGrid | None) -> LightPoints:
    """`sampling.world` DIRECTIONAL points for the world. Without a grid
    (world_grid; None for a uniform colour): directions spread evenly over
    the sphere, each with irradiance L 4 pi / k. With one: grid pixels
    chosen in proportion to its weight, each point at a direction uniform
    over its pixel and carrying L(pixel) x solid angle / (k x probability)."""
    color = np.asarray(scene.world_color, np.float64)
    k = max(1, sampling.world)
    if not np.any(color > 0):
        return LightPoints.concatenate([])
    seed = stable_seed(sampling.seed, "world")
    if grid is None:
        dirs = fibonacci_sphere(k, seed)
        return make_points(DIRECTIONAL, dirs, np.zeros(3), color * (4.0 * np.pi / k),
                           WORLD_SOURCE)
    h, w = grid.weight.shape
    weight = grid.weight.ravel()
    if weight.sum() <= 0:
        return LightPoints.concatenate([])
    cdf = np.cumsum(weight)
    u = stratified_square(k, seed)
    pick = (rng(seed + 1).permutation(k) + u[:, 0]) / k
    idx = np.minimum(np.searchsorted(cdf, pick * cdf[-1], side="right"), h * w - 1)
    row, col = idx // w, idx % w
    dirs = pixel_directions(row, col, rng(seed + 2).random((k, 2)), h, w)
    probability = weight[idx] / cdf[-1]
    irradiance = (grid.pixels.reshape(-1, 3)[idx]
                  * (grid.solid_angle[row] / (k * probability))[:, None])
    return make_points(DIRECTIONAL, dirs, np.zeros(3), irradiance, WORLD_SOURCE)
