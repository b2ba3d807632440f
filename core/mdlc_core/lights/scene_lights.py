"""Blender's lights discretised into light points (lights/points.py), in
Cycles' units.

A point light of P watts has intensity P / (4 pi) (Cycles' `eval_fac`,
intern/cycles/scene/light.cpp); an area light of P watts has radiance
P / (pi A); a sun of strength S gives irradiance S facing it. Spot masks and
spreads are per point, so a cluster of points stays a plain sum.
"""
from __future__ import annotations

import numpy as np

from ..sampling import (concentric_disk, projected_disk_ball, stable_seed, stratified_square,
                        to_frames, uniform_cone)
from ..scene import LUMINANCE, Light, at_instants
from ..settings import LightSampling
from .points import DIRECTIONAL, NO_SPOT, OMNI, ORIENTED, LightPoints, make_points


def _axis(m: np.ndarray, c: int) -> np.ndarray:
    return np.asarray(m, np.float64)[:3, c]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def spot_parameters(light: Light) -> tuple[float, float]:
    """(cos_half, smooth) as Cycles: mask = smoothstep((z - cos_half) * smooth),
    smooth = 1 / ((1 - cos_half) * blend); blend 0 gives a hard edge (inf)."""
    cos_half = float(np.cos(light.spot_size * 0.5))
    denom = (1.0 - cos_half) * light.spot_blend
    return cos_half, (1.0 / denom if denom > 0 else np.inf)


def spread_parameters(spread: float) -> tuple[float, float] | None:
    """Cycles' area-light spread: factor max((tan_h - tan theta) * norm, 0)
    with h = spread / 2; None when spread is 180 degrees (Lambertian)."""
    if spread >= np.pi - 1e-6:
        return None
    half = max(0.5 * spread, 1e-4)
    norm = 1.0 / (np.tan(half) - half) if half > 0.05 else 3.0 / half ** 3
    return float(np.tan(half)), float(norm)


def emitter_area(light: Light) -> float:
    """Cycles' Light::area(): the area its power is spread over (m^2; sphere
    4 pi r^2 or 4 for a point, the scaled shape for area lights, pi sin^2(h)
    for a sun of half-angle h, else 1)."""
    m = np.asarray(light.matrix, np.float64)
    if light.kind in ("POINT", "SPOT"):
        return 4.0 * np.pi * light.radius ** 2 if light.radius > 0 else 4.0
    if light.kind == "AREA":
        sy = light.size if light.shape in ("SQUARE", "DISK") else light.size_y
        a = np.linalg.norm(m[:3, 0]) * light.size * np.linalg.norm(m[:3, 1]) * sy
        return a * (np.pi / 4 if light.shape in ("DISK", "ELLIPSE") else 1.0)
    half = 0.5 * light.angle
    return np.pi * np.sin(half) ** 2 if half > 0 else 1.0


def discretise_light(light: Light, index: int, sampling: LightSampling,
                     share: float = 1.0) -> LightPoints:
    """Turn one Light into light points (units: the module docstring and
    lights/points.py). share in (0, 1] scales the point count of area,
    sphere and sun lights (at least one point)."""
    rgb = np.asarray(light.color, np.float64) * light.power
    if not light.normalize:
        rgb = rgb * emitter_area(light)  # Cycles then skips the 1/area
    m = np.asarray(light.matrix, np.float64)
    centre = m[:3, 3]
    seed = stable_seed(sampling.seed, light.name, index)
    if light.kind in ("POINT", "SPOT"):
        spot = spot_parameters(light) if light.kind == "SPOT" else None
        intensity = rgb / (4.0 * np.pi)
        r = float(light.radius)
        if r <= 0.0:
            return make_points(OMNI, centre[None], np.zeros(3), intensity, index, m, spot=spot)
        k = max(1, int(np.ceil(sampling.sphere * share)))
        # Cycles samples a sphere light's visible cap (or, with soft falloff, a
        # disk facing the shaded point): seen from anywhere, a uniform disk of
        # radius r. Points in the ball with density 1 / sqrt(r^2 - |p|^2) project
        # to exactly that from every direction, and as omni points their total
        # intensity is I whatever the direction. Soft falloff, E = I / (d^2 + r^2),
        # adds r^2 to d^2; the true sphere (E = I / d^2) needs no offset.
        pos = centre + r * projected_disk_ball(k, seed)
        offset = r * r if light.soft_falloff else 0.0
        return make_points(OMNI, pos, np.zeros(3), intensity / k, index, m,
                           falloff_offset=offset, spot=spot)
    if light.kind == "AREA":
        k = max(1, int(np.ceil(sampling.area * share)))
        u_axis, v_axis = _axis(m, 0) * light.size, _axis(m, 1) * light.size_y
        if light.shape in ("SQUARE", "DISK"):
            v_axis = _axis(m, 1) * light.size
        uv = stratified_square(k, seed)
        if light.shape in ("DISK", "ELLIPSE"):
            local = 0.5 * concentric_disk(uv)
            area = np.pi / 4.0
        else:
            local = uv - 0.5
            area = 1.0
        area *= np.linalg.norm(u_axis) * np.linalg.norm(v_axis)
        pos = centre + local[:, :1] * u_axis + local[:, 1:] * v_axis
        normal = _unit(-_axis(m, 2))
        # Radiance P / (pi A); each of k points carries L A / k along its normal.
        return make_points(ORIENTED, pos, normal, rgb / (np.pi * k), index, m,
                           spread=spread_parameters(light.spread))
    if light.kind == "SUN":
        towards = _unit(_axis(m, 2))
        half = 0.5 * float(light.angle)
        k = max(1, int(np.ceil(sampling.sun * share))) if half > 0 else 1
        if half <= 0:
            return make_points(DIRECTIONAL, towards[None], np.zeros(3), rgb, index)
        local = uniform_cone(k, np.cos(half), seed)
        dirs = to_frames(local, np.broadcast_to(towards, local.shape))
        # Disc radiance S / (pi sin^2 h) over solid angle 2 pi (1 - cos h), split in k.
        weight = 2.0 / (k * (1.0 + np.cos(half)))
        return make_points(DIRECTIONAL, dirs, np.zeros(3), rgb * weight, index)
    raise ValueError(f"unknown light kind {light.kind!r}")


def light_shares(lights: list[Light]) -> np.ndarray:
    """Each light's power relative to the brightest light of its kind
    (point and spot, area, sun; luminance of colour x power): the share of
    the user's per-light point count it gets, so that dim lights, whose
    errors matter less, take fewer points and no light takes more than the
    brightest."""
    n = len(lights)
    color = np.array([l.color for l in lights], np.float64).reshape(n, 3)
    power = np.array([l.power for l in lights], np.float64)
    area = np.array([1.0 if l.normalize else emitter_area(l) for l in lights])
    lum = np.maximum(0.0, (color @ LUMINANCE) * power * area)
    group = np.array([{"SPOT": "POINT"}.get(l.kind, l.kind) for l in lights])
    share = np.ones(n)
    for kind in set(group):
        sel = group == kind
        top = lum[sel].max()
        if top > 0:
            share[sel] = lum[sel] / top
    return share


def _is_point(light: Light) -> bool:
    """A static point or spot light without a radius: one OMNI point."""
    return light.kind in ("POINT", "SPOT") and light.radius <= 0.0 and light.motion is None


def _point_lights(lights: list[Light], index: np.ndarray) -> LightPoints:
    """discretise_light of many static radius-0 point and spot lights at
    once (lights[k] has index index[k]): one OMNI point each, intensity
    colour x power / (4 pi) (x 4 m^2 when not normalised, Cycles' area of a
    point light)."""
    n = len(lights)
    m = np.array([l.matrix for l in lights], np.float64).reshape(n, 4, 4)
    color = np.array([l.color for l in lights], np.float64).reshape(n, 3)
    power = np.array([l.power for l in lights], np.float64)
    scale = np.where([l.normalize for l in lights], 1.0, 4.0)
    spot = np.array([l.kind == "SPOT" for l in lights], bool)
    size = np.array([l.spot_size for l in lights], np.float64)
    blend = np.array([l.spot_blend for l in lights], np.float64)
    cos_half = np.cos(size * 0.5)
    denom = (1.0 - cos_half) * blend
    smooth = np.full(n, np.inf)
    np.divide(1.0, denom, out=smooth, where=denom > 0)
    to_local = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    if spot.any():
        to_local[spot] = np.linalg.inv(m[spot, :3, :3])
    points = make_points(OMNI, m[:, :3, 3], np.zeros(3),
                         color * power[:, None] * scale[:, None] / (4.0 * np.pi), 0)
    points.spot_cos_half = np.where(spot, cos_half, NO_SPOT)
    points.spot_smooth = np.where(spot, smooth, 0.0)
    points.spot_to_local = to_local
    points.source = np.asarray(index, np.int64)
    return points


def discretise_lights(lights: list[Light], sampling: LightSampling) -> LightPoints:
    """Every light's points, in the order of the lights; a moving light's
    once per time instant, at its transform then and with that time. Static
    point and spot lights without a radius (one point each, the bulk of
    scenes with many lights) are discretised together."""
    share = light_shares(lights)
    simple = np.array([_is_point(l) for l in lights], bool)
    parts = []
    if simple.any():
        index = np.flatnonzero(simple)
        parts.append(_point_lights([lights[i] for i in index], index))
    for i in np.flatnonzero(~simple):
        for t, placed in at_instants(lights[i]):
            points = discretise_light(placed, int(i), sampling, share[i])
            points.time[:] = t
            parts.append(points)
    points = LightPoints.concatenate(parts)
    order = np.argsort(points.source, kind="stable")
    return LightPoints(*(getattr(points, f)[order] for f in LightPoints.__dataclass_fields__))
