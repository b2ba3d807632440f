"""Light shapes seen directly by eye rays (added outside the light sum).

Area lights are one-sided quads or ellipses of radiance P / (pi A) facing
local -Z; point and spot lights with a radius are spheres of radiance
P / (4 pi^2 r^2) (spots masked by their cone). Matches Cycles' camera
visibility of lights (`visible_camera`). The shapes are a table (one row
per camera-visible shape) that a compiled loop tests every eye ray
against, keeping the nearest hit in front of the ray's surface.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np

from ..cuts.pair_terms import spot_mask, spread_factor
from ..jit import jit
from ..scene import Light
from .points import NO_SPOT
from .scene_lights import emitter_area, spot_parameters, spread_parameters

RECTANGLE, ELLIPSE, SPHERE = 0, 1, 2

Shapes = namedtuple("Shapes", [
    "kind", "centre", "normal", "u_axis", "v_axis", "radius", "radiance", "spread_tan",
    "spread_norm", "spot_cos_half", "spot_smooth", "spot_to_local", "group"])


def _radiance(light: Light) -> np.ndarray:
    rgb = np.asarray(light.color, np.float64) * light.power
    if light.normalize:
        rgb = rgb / emitter_area(light)
    return rgb / np.pi


def visible_shapes(lights: list[Light], groups: np.ndarray | None = None) -> Shapes:
    """The table of camera-visible light shapes: area lights and point or
    spot lights with a radius. u_axis, v_axis map a point's offset from the
    centre to the shape's unit coordinates (|u|, |v| <= 1/2 inside); group:
    each shape's light group (groups[light], -1 without)."""
    rows = []
    for index, light in enumerate(lights):
        if not light.visible_camera or light.kind == "SUN":
            continue
        m = np.asarray(light.matrix, np.float64)
        centre = m[:3, 3]
        spread, spot = (np.inf, 0.0), (NO_SPOT, 0.0)
        to_local = np.eye(3)
        if light.kind == "AREA":
            sy = light.size if light.shape in ("SQUARE", "DISK") else light.size_y
            kind = ELLIPSE if light.shape in ("DISK", "ELLIPSE") else RECTANGLE
            normal = -m[:3, 2] / np.linalg.norm(m[:3, 2])
            u = m[:3, 0] / (np.dot(m[:3, 0], m[:3, 0]) * light.size)
            v = m[:3, 1] / (np.dot(m[:3, 1], m[:3, 1]) * sy)
            spread = spread_parameters(light.spread) or spread
            radius = 0.0
        elif light.radius > 0:
            kind, normal, u, v, radius = SPHERE, np.zeros(3), np.zeros(3), np.zeros(3), light.radius
            if light.kind == "SPOT":
                spot = spot_parameters(light)
                to_local = np.linalg.inv(m[:3, :3])
        else:
            continue
        group = -1 if groups is None else int(groups[index])
        rows.append((kind, centre, normal, u, v, radius, _radiance(light), *spread, *spot,
                     to_local, group))
    if not rows:
        return Shapes(np.zeros(0, np.int64), *(np.zeros((0, 3)),) * 4, np.zeros(0),
                      np.zeros((0, 3)), *(np.zeros(0),) * 4, np.zeros((0, 3, 3)),
                      np.zeros(0, np.int64))
    cols = list(zip(*rows))
    return Shapes(np.array(cols[0], np.int64), *(np.array(c, np.float64) for c in cols[1:-1]),
                  np.array(cols[-1], np.int64))


@jit
def _nearest_shapes(sh, origin, direction, t_surface, out, which):
    for r in range(len(origin)):
        ox, oy, oz = origin[r, 0], origin[r, 1], origin[r, 2]
        dx, dy, dz = direction[r, 0], direction[r, 1], direction[r, 2]
        nearest = t_surface[r]
        for k in range(len(sh.kind)):
            cx = sh.centre[k, 0] - ox
            cy = sh.centre[k, 1] - oy
            cz = sh.centre[k, 2] - oz
            if sh.kind[k] == SPHERE:
                b = -(cx * dx + cy * dy + cz * dz)  # (origin - centre) . direction
                disc = b * b - (cx * cx + cy * cy + cz * cz - sh.radius[k] ** 2)
                if disc <= 0.0:
                    continue
                t = -b - np.sqrt(disc)
                if not (t > 0.0 and t < nearest):
                    continue
                f = 1.0
                if sh.spot_cos_half[k] > NO_SPOT:
                    m = sh.spot_to_local[k]
                    lx = -(m[0, 0] * dx + m[0, 1] * dy + m[0, 2] * dz)
                    ly = -(m[1, 0] * dx + m[1, 1] * dy + m[1, 2] * dz)
                    lz = -(m[2, 0] * dx + m[2, 1] * dy + m[2, 2] * dz)
                    f = spot_mask(lx, ly, lz, sh.spot_cos_half[k], sh.spot_smooth[k])
            else:
                nx, ny, nz = sh.normal[k, 0], sh.normal[k, 1], sh.normal[k, 2]
                denom = dx * nx + dy * ny + dz * nz
                if denom >= 0.0:  # one-sided: the ray travels against the emission
                    continue
                t = (cx * nx + cy * ny + cz * nz) / denom
                if not (t > 0.0 and t < nearest):
                    continue
                px, py, pz = t * dx - cx, t * dy - cy, t * dz - cz  # hit - centre
                u = px * sh.u_axis[k, 0] + py * sh.u_axis[k, 1] + pz * sh.u_axis[k, 2]
                v = px * sh.v_axis[k, 0] + py * sh.v_axis[k, 1] + pz * sh.v_axis[k, 2]
                if sh.kind[k] == ELLIPSE:
                    if u * u + v * v > 0.25:
                        continue
                elif abs(u) > 0.5 or abs(v) > 0.5:
                    continue
                f = spread_factor(-denom, sh.spread_tan[k], sh.spread_norm[k])
            nearest = t
            which[r] = k
            for c in range(3):
                out[r, c] = sh.radiance[k, c] * f


def emitted_radiance(shapes: Shapes, origin: np.ndarray, direction: np.ndarray,
                     t_surface: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Radiance (N, 3) of the nearest visible light shape in front of each
    eye ray's surface hit (t_surface, inf for misses), and that shape's
    light group (N,) (-1: none, or no shape)."""
    out = np.zeros((len(origin), 3))
    which = np.full(len(origin), -1, np.int64)
    if len(shapes.kind):
        _nearest_shapes(shapes, np.ascontiguousarray(origin, np.float64),
                        np.ascontiguousarray(direction, np.float64),
                        np.ascontiguousarray(t_surface, np.float64), out, which)
    group = np.where(which >= 0, shapes.group[np.maximum(which, 0)], -1) if len(
        shapes.kind) else which
    return out, group
