"""Light shapes seen directly by eye rays (added outside the light sum).

Area lights are one-sided quads or ellipses of radiance P / (pi A) facing
local -Z; point and spot lights with a radius are spheres of radiance
P / (4 pi^2 r^2) (spots masked by their cone). Matches Cycles' camera
visibility of lights (`visible_camera`).
"""
from __future__ import annotations

import numpy as np

from ..cuts.pair_terms import spot_attenuation, spread_attenuation
from ..scene import Light
from .scene_lights import emitter_area, spot_parameters, spread_parameters


def _spot(light: Light, to_point: np.ndarray) -> np.ndarray:
    local = to_point @ np.linalg.inv(np.asarray(light.matrix)[:3, :3]).T
    return spot_attenuation(local, *spot_parameters(light))


def _radiance(light: Light) -> np.ndarray:
    rgb = np.asarray(light.color, np.float64) * light.power
    if light.normalize:
        rgb = rgb / emitter_area(light)
    return rgb / np.pi


def emitted_radiance(lights: list[Light], origin: np.ndarray, direction: np.ndarray,
                     t_surface: np.ndarray) -> np.ndarray:
    """Radiance (N, 3) of the nearest visible light shape in front of each
    eye ray's surface hit (t_surface, inf for misses)."""
    n = len(origin)
    out = np.zeros((n, 3))
    nearest = np.array(t_surface, np.float64)
    for light in lights:
        if not light.visible_camera or light.kind == "SUN":
            continue
        m = np.asarray(light.matrix, np.float64)
        c = m[:3, 3]
        if light.kind == "AREA":
            normal = -m[:3, 2] / np.linalg.norm(m[:3, 2])
            denom = direction @ normal
            front = denom < 0  # one-sided: the ray travels against the emission
            t = np.where(front, ((c - origin) @ normal) / np.where(front, denom, -1.0), np.inf)
            p = origin + direction * np.where(np.isfinite(t), t, 0.0)[:, None]
            sy = light.size if light.shape in ("SQUARE", "DISK") else light.size_y
            u = ((p - c) @ m[:3, 0]) / (np.dot(m[:3, 0], m[:3, 0]) * light.size)
            v = ((p - c) @ m[:3, 1]) / (np.dot(m[:3, 1], m[:3, 1]) * sy)
            if light.shape in ("DISK", "ELLIPSE"):
                inside = u * u + v * v <= 0.25
            else:
                inside = (np.abs(u) <= 0.5) & (np.abs(v) <= 0.5)
            ok = front & inside & (t > 0) & (t < nearest)
            if ok.any():
                value = np.broadcast_to(_radiance(light), (int(ok.sum()), 3)).copy()
                spread = spread_parameters(light.spread)
                if spread is not None:
                    value *= spread_attenuation(-denom[ok], *spread)[:, None]
                out[ok] = value
                nearest[ok] = t[ok]
        elif light.radius > 0:
            oc = origin - c
            b = np.einsum("ij,ij->i", oc, direction)
            disc = b * b - (np.einsum("ij,ij->i", oc, oc) - light.radius ** 2)
            t = -b - np.sqrt(np.maximum(disc, 0.0))
            ok = (disc > 0) & (t > 0) & (t < nearest)
            if ok.any():
                value = np.broadcast_to(_radiance(light), (int(ok.sum()), 3)).copy()
                if light.kind == "SPOT":
                    value *= _spot(light, -direction[ok])[:, None]
                out[ok] = value
                nearest[ok] = t[ok]
    return out
