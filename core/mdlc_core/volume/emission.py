"""Emissive media as light points, so that their light reaches surfaces and
other media (what the eye sees of them directly is gathered along the eye
rays, volume/gather.py).

The budget of points is shared among the emissive media in proportion to
their power. A homogeneous medium's points are drawn uniformly in the box
of its boundary triangles and kept where the medium holds them; each is
an OMNI point of intensity emission x (box volume / points drawn), W/sr.
A grid medium's points are drawn in voxels chosen in proportion to their
density (uniformly within the voxel), each of intensity emission x voxel
volume x total density / points; a medium emitting evenly where its
density is above 0 (MediaTable.emission_even) weighs those voxels by 1. Both are unbiased for the emitted power;
a point lights what is nearer than the points' spacing as if it were at
that spacing (min_distance2, as VPLs clamp), so the emission's
granularity does not show as bright specks. Shadow rays from them cross
the medium itself, so self-absorption is in the transmittance.
"""
from __future__ import annotations

import numpy as np

from ..lights.points import OMNI, LightPoints, make_points
from ..sampling import rng
from ..scene import LUMINANCE
from ..trace.geometry import Geometry
from .tracing import MediaTracer

VOLUME_EMISSION_SOURCE = -4  # LightPoints.source of points of emissive media


def _emitting(values: np.ndarray, even: bool) -> np.ndarray:
    """A grid's emission weight per voxel (float64): its density, or 1
    where the density is above 0 when the medium emits evenly."""
    v = np.asarray(values, np.float64)
    return (v > 0).astype(np.float64) if even else v


def volume_light_points(media: MediaTracer, geometry: Geometry, count: int,
                        seed: int = 0) -> LightPoints:
    """About `count` light points over the scene's emissive media (the world
    medium's emission lights nothing: it has no finite extent)."""
    table = media.media
    parts, powers = [], []
    for m in range(len(table.extinction)):
        emit = table.emission[m]
        if m == table.world or emit @ LUMINANCE <= 0:
            continue
        grid = table.grids[m]
        if grid is not None:
            voxel = abs(np.linalg.det(np.linalg.inv(grid.world_to_index)[:3, :3]))
            mass = float(_emitting(grid.values, table.emission_even[m]).sum()) * voxel
            if mass > 0:
                parts.append((m, grid, voxel))
                powers.append(mass * emit @ LUMINANCE)
            continue
        rows = np.nonzero(table.row_medium == m)[0]
        if len(rows) == 0:
            continue
        corners = geometry.vertices[geometry.triangles[rows].reshape(-1)].astype(np.float64)
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        parts.append((m, (lo, hi), float(np.prod(hi - lo))))
        powers.append(float(np.prod(hi - lo)) * emit @ LUMINANCE)  # an upper estimate
    if not parts or count <= 0:
        return LightPoints.concatenate([])
    share = np.maximum(1, np.round(count * np.array(powers) / sum(powers)).astype(int))
    gen = rng(seed + 7013)
    out = []
    for (m, where, size), n in zip(parts, share):
        emit = table.emission[m]
        if isinstance(where, tuple):
            lo, hi = where
            p = lo + gen.random((n, 3)) * (hi - lo)
            keep = media.inside(p, m)
            p = p[keep]
            intensity = emit * size / n
            spacing2 = (size / n) ** (2.0 / 3.0)
        else:
            density = _emitting(where.values, table.emission_even[m]).reshape(-1)
            cdf = np.cumsum(density)
            pick = np.minimum(np.searchsorted(cdf, (np.arange(n) + gen.random(n)) / n * cdf[-1],
                                              side="right"), len(density) - 1)
            ijk = np.stack(np.unravel_index(pick, where.values.shape), axis=1)
            index = ijk - 0.5 + gen.random((n, 3))
            to_world = np.linalg.inv(where.world_to_index)
            p = index @ to_world[:3, :3].T + to_world[:3, 3]
            intensity = emit * size * cdf[-1] / n
            spacing2 = (size * np.count_nonzero(density) / n) ** (2.0 / 3.0)
        if len(p):
            out.append(make_points(OMNI, p, np.zeros(3), intensity, VOLUME_EMISSION_SOURCE,
                                   min_distance2=spacing2))
    return LightPoints.concatenate(out)
