"""Where shadow rays of smooth-shaded surfaces start (the rays themselves
are cast by cuts/pair_terms.shadow_ray, compiled).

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

from .geometry import Geometry


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot products over the last axis."""
    return np.einsum("...i,...i->...", a, b)


def terminator_offsets(geometry: Geometry, tri, u, v, ng) -> np.ndarray:
    """Cycles' shadow-terminator offset for hits on triangles tri at
    barycentrics (u, v): the vector (K, 3), metres, from the flat facet to
    the round surface its corner normals describe (Hanika, "Hacking the
    Shadow Terminator", Ray Tracing Gems II, 2021, as Cycles'
    shadow_ray_smooth_surface_offset computes it: a parabola through the
    three vertex tangent planes, held within their linear envelope). ng
    is the hit's geometric normal as shaded (facing the eye). Zero on flat
    triangles, whose corner normals all equal the facet's."""
    corners = geometry.vertices[geometry.triangles[tri]].astype(np.float64)  # (K, 3, 3)
    normals = geometry.corner_normals[tri].astype(np.float64)
    v0, v1, v2 = corners[:, 0], corners[:, 1], corners[:, 2]
    n0, n1, n2 = normals[:, 0], normals[:, 1], normals[:, 2]
    b0, b1 = 1.0 - u - v, u  # weights of corners 0 and 1 (Embree's u, v weigh 1 and 2)
    b2 = v
    p = v0 * b0[:, None] + v1 * b1[:, None] + v2 * b2[:, None]
    n = n0 * b0[:, None] + n1 * b1[:, None] + n2 * b2[:, None]
    a = dot(n2 - n0, v0 - v2)
    b = dot(n2 - n1, v1 - v2)
    c = dot(n1 - n0, v1 - v0)
    h = a * b0 * (b0 - 1.0) + (a + b + c) * b0 * b1 + b * b1 * (b1 - 1.0)
    front = dot(n, ng) > 0
    sign = np.where(front, 1.0, -1.0)[:, None]  # the envelope on the side n points to
    lift = []
    for vi, ni, others in ((v0, n0, (v1, v2)), (v1, n1, (v0, v2)), (v2, n2, (v0, v1))):
        reach = np.maximum(np.maximum(dot(sign * (others[0] - vi), ni),
                                      dot(sign * (others[1] - vi), ni)), 0.0)
        lift.append(np.maximum(dot(sign * (vi - p), ni) + reach, 0.0))
    envelope = np.minimum(np.minimum(lift[0], lift[1]), lift[2])
    h = np.where(front, np.maximum(envelope, 0.5 * h), np.minimum(-envelope, 0.5 * h))
    return n * h[:, None]


def hit_terminators(geometry: Geometry, tri, u, v, ng) -> tuple[np.ndarray, np.ndarray]:
    """The shadow-terminator offset (K, 3) and its object's cutoff (K,) for
    hits on triangles tri at barycentrics (u, v) with geometric normal ng
    (as shaded): terminator_offsets where the cutoff is above 0 (the
    object's Geometry Offset is on), else zero."""
    cutoff = geometry.tri_terminator[tri].astype(np.float64)
    offset = np.zeros((len(tri), 3))
    on = np.nonzero(cutoff > 0)[0]
    if len(on):
        offset[on] = terminator_offsets(geometry, tri[on], u[on], v[on], ng[on])
    return offset, cutoff
