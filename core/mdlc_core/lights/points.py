"""Light points: lights, emissive surfaces, the world and indirect light
discretised into points, stored as parallel arrays.

Three kinds (Lightcuts 2005): OMNI (isotropic points), ORIENTED (cosine
emitters: area-light samples, true-sphere samples), DIRECTIONAL (sun). Each
point carries RGB `intensity`:
- OMNI: radiant intensity, W/sr.
- ORIENTED: radiant intensity along `normal`, W/sr; it falls off as the
  cosine to the normal (and the area light's spread, if any).
- DIRECTIONAL: irradiance, W/m^2, on a surface facing `direction`.
Spot masks and spreads are per point, so a cluster of points stays a plain
sum.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

OMNI, ORIENTED, DIRECTIONAL = 0, 1, 2
KINDS = (OMNI, ORIENTED, DIRECTIONAL)
NO_SPOT = -2.0  # spot_cos_half for points without a cone
VPL_SOURCE = -3  # LightPoints.source of virtual point lights (indirect light)


@dataclass
class LightPoints:
    """N light points as parallel arrays.

    kind (N,) int8; position (N, 3) (DIRECTIONAL: unit vector towards the
    light); normal (N, 3) emission axis for ORIENTED, else 0; intensity (N, 3);
    falloff_offset (N,) m^2 added to d^2 (soft-falloff point lights);
    spot_cos_half, spot_smooth (N,) and spot_to_local (N, 3, 3), the light's
    inverse linear transform (spot cone in local -Z); spread_tan, spread_norm
    (N,) (spread_tan = inf: Lambertian); source (N,) index of the Light;
    min_distance2 (N,) m^2, the clamp of d^2 from below (VPLs, else 0);
    time (N,) the time instant a point exists at (-1: always): a pair
    only contributes when its gather point has that time; group (N,) the
    light group (Scene.group_index) its light counts in (-1: none);
    phase_g (N,) for OMNI points of light scattered in a medium (volume
    VPLs): the |anisotropy| of the Henyey-Greenstein lobe they emit
    about `normal` (the direction the light travelled in, reversed for
    backward scattering; the intensity is the isotropic part: the lobe
    multiplies it by volume.media.phase_ratio), 0 for isotropic points;
    bounce (N,) int32 the bounces the light has made (0: lights, k: a VPL
    left by a path's k-th hit or scattering).
    """
    kind: np.ndarray
    position: np.ndarray
    normal: np.ndarray
    intensity: np.ndarray
    falloff_offset: np.ndarray
    spot_cos_half: np.ndarray
    spot_smooth: np.ndarray
    spot_to_local: np.ndarray
    spread_tan: np.ndarray
    spread_norm: np.ndarray
    source: np.ndarray
    min_distance2: np.ndarray
    time: np.ndarray
    group: np.ndarray
    phase_g: np.ndarray
    bounce: np.ndarray

    def __len__(self) -> int:
        return len(self.kind)

    @staticmethod
    def concatenate(parts: list["LightPoints"]) -> "LightPoints":
        if not parts:
            return LightPoints(np.zeros(0, np.int8), np.zeros((0, 3)), np.zeros((0, 3)),
                               np.zeros((0, 3)), np.zeros(0), np.zeros(0), np.zeros(0),
                               np.zeros((0, 3, 3)), np.zeros(0), np.zeros(0),
                               np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int32),
                               np.zeros(0, np.int32), np.zeros(0), np.zeros(0, np.int32))
        return LightPoints(*(np.concatenate([getattr(p, f) for p in parts])
                             for f in LightPoints.__dataclass_fields__))


def make_points(kind, position, normal, intensity, source, light_to_world=None,
                falloff_offset=0.0, spot=None, spread=None, min_distance2=0.0,
                time=-1, group=-1, phase_g=0.0, bounce=0) -> LightPoints:
    """LightPoints of one kind at `position` (N, 3); normal and intensity are
    per point or shared; spot = (cos_half, smooth) with light_to_world's
    linear part as the cone frame; spread = (tan_half, norm)."""
    n = len(position)
    cos_half, smooth = NO_SPOT, 0.0
    to_local = np.broadcast_to(np.eye(3), (n, 3, 3))
    if spot is not None:
        cos_half, smooth = spot
        to_local = np.broadcast_to(np.linalg.inv(light_to_world[:3, :3]), (n, 3, 3))
    tan_h, norm = (np.inf, 0.0) if spread is None else spread
    return LightPoints(
        kind=np.full(n, kind, np.int8), position=np.asarray(position, np.float64),
        normal=np.broadcast_to(normal, (n, 3)).astype(np.float64),
        intensity=np.broadcast_to(intensity, (n, 3)).astype(np.float64),
        falloff_offset=np.full(n, falloff_offset), spot_cos_half=np.full(n, cos_half),
        spot_smooth=np.full(n, smooth), spot_to_local=np.array(to_local, np.float64),
        spread_tan=np.full(n, tan_h), spread_norm=np.full(n, norm),
        source=np.full(n, source, np.int64), min_distance2=np.full(n, float(min_distance2)),
        time=np.broadcast_to(np.asarray(time, np.int32), (n,)).copy(),
        group=np.broadcast_to(np.asarray(group, np.int32), (n,)).copy(),
        phase_g=np.broadcast_to(np.asarray(phase_g, np.float64), (n,)).copy(),
        bounce=np.full(n, bounce, np.int32))

