"""Shadow rays from gather points to light points.

A shadow ray leaves the gather point off its surface (tracer.offset_origins)
and is aimed at the light point, stopping just short of it. On
smooth-shaded triangles Cycles starts rays that graze the light's horizon
from the round surface the corner normals describe instead of the flat
facet (its object setting Shadow Terminator > Geometry Offset, the cutoff):
without that, a facet whose shading normal faces the light while the
facet itself does not is shadowed by its own mesh, and the terminator of
a coarse smooth mesh comes out dark and blocky. MDLC does the same, so
that both engines shade smooth meshes alike.
"""
from __future__ import annotations

import numpy as np

from .shading import ShadingPoints
from .tracer import offset_origins


def _terminator_origins(points: ShadingPoints, j: np.ndarray, w: np.ndarray,
                        steps: np.ndarray, origins: np.ndarray) -> None:
    """Cycles' shadow_ray_offset for pairs of smooth points: with NL = n . w
    (shading normal) and NgL = ng . w (geometric), the origin moves by the
    point's terminator offset times amount = clamp(2 - (NgL + NL) / cutoff)
    when NL < cutoff, else clamp(1 - NgL / cutoff); where it moves and NgL
    <= 0 the ray may hit its own facet (Cycles stops skipping it), so it
    leaves from the eye's side of the facet. Pairs with NL < 0 (light
    behind the shading normal) carry no reflected light in MDLC's
    materials (no rough transmission) and keep the plain offset. Updates
    `origins` in place."""
    cutoff = points.terminator_cutoff[j]
    k = np.nonzero(cutoff > 0)[0]
    if len(k) == 0:
        return
    jk, wk, c = j[k], w[k], cutoff[k]
    nl = np.einsum("ij,ij->i", points.normal[jk], wk)
    ngl = np.einsum("ij,ij->i", points.geometric_normal[jk], wk)
    amount = np.where(nl < c, np.clip(2.0 - (ngl + nl) / c, 0.0, 1.0),
                      np.clip(1.0 - ngl / c, 0.0, 1.0))
    move = np.nonzero((amount > 0) & (nl >= 0))[0]
    if len(move) == 0:
        return
    jm = jk[move]
    origins[k[move]] = (points.position[jm] + amount[move, None] * points.terminator[jm]
                        + steps[k[move]])


def shadow_rays(points: ShadingPoints, j: np.ndarray, steps: np.ndarray, w: np.ndarray,
                dist: np.ndarray, target: np.ndarray):
    """Shadow rays (origins, unit directions, tmax) for pairs of gather
    points j (indices into points) and light points at `target` (K, 3),
    seen in unit directions w at distances dist (inf: directional);
    steps (K, 3) the surface offsets of the points (tracer.surface_steps).
    Rays are aimed from their origin at the light point (a parallel shift
    could graze past a light point that sits just off an emitting surface)
    and stop just short of it. Directional lights keep w."""
    origins = offset_origins(points.position[j], points.geometric_normal[j], w, steps)
    if points.terminator is not None:
        _terminator_origins(points, j, w, steps, origins)
    positional = np.isfinite(dist)
    if positional.any():
        v = target[positional] - origins[positional]
        d = np.linalg.norm(v, axis=1)
        w = w.copy()
        dist = dist.copy()
        w[positional] = v / np.maximum(d, 1e-30)[:, None]
        dist[positional] = d
    return origins, w, dist * (1.0 - 1e-6) - 1e-6
