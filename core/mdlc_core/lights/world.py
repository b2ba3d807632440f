"""The world background: a uniform colour or an equirectangular environment
map (Blender's Environment Texture), as directional light points and as the
radiance eye rays see when they miss.

Equirectangular convention (Cycles' direction_to_equirectangular): for a
unit direction d, u = (atan2(d.y, d.x) - pi) / (-2 pi), v = 1 - acos(d.z) / pi;
texture rows are bottom-up, so v = 1 is the zenith.
"""
from __future__ import annotations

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


def world_light_points(scene: Scene, sampling: LightSampling) -> LightPoints:
    """`sampling.world` DIRECTIONAL points for the world. A uniform colour:
    directions spread evenly over the sphere, each with irradiance L 4 pi / k.
    A map: pixels chosen in proportion to luminance x solid angle, each point
    carrying L(pixel) x solid angle / (k x probability)."""
    color = np.asarray(scene.world_color, np.float64)
    k = max(1, sampling.world)
    if not np.any(color > 0):
        return LightPoints.concatenate([])
    seed = stable_seed(sampling.seed, "world")
    if scene.world_texture is None:
        dirs = fibonacci_sphere(k, seed)
        return make_points(DIRECTIONAL, dirs, np.zeros(3), color * (4.0 * np.pi / k),
                           WORLD_SOURCE)
    pixels = scene.world_texture.pixels.astype(np.float64) * color
    h, w = pixels.shape[:2]
    theta = np.pi * (1.0 - (np.arange(h) + 0.5) / h)  # row centres, bottom row = nadir
    solid_angle = (np.sin(theta) * (np.pi / h) * (2.0 * np.pi / w))[:, None]  # (h, 1)
    weight = (np.maximum(pixels @ LUMINANCE, 0.0) * solid_angle).ravel()
    if weight.sum() <= 0:
        return LightPoints.concatenate([])
    cdf = np.cumsum(weight)
    u = stratified_square(k, seed)
    pick = (rng(seed + 1).permutation(k) + u[:, 0]) / k
    idx = np.minimum(np.searchsorted(cdf, pick * cdf[-1], side="right"), h * w - 1)
    row, col = idx // w, idx % w
    jitter = rng(seed + 2).random((k, 2))
    dirs = uv_to_direction(np.stack([(col + jitter[:, 0]) / w, (row + jitter[:, 1]) / h], 1))
    probability = weight[idx] / cdf[-1]
    omega = np.broadcast_to(solid_angle, (h, w)).ravel()[idx]
    irradiance = pixels.reshape(-1, 3)[idx] * (omega / (k * probability))[:, None]
    return make_points(DIRECTIONAL, dirs, np.zeros(3), irradiance, WORLD_SOURCE)
