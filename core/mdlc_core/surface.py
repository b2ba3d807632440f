"""Surface attributes at ray hits, shared by eye rays and light paths."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import Geometry


@dataclass
class SurfaceHits:
    """K hits: position, shading normal and geometric normal (both facing
    the ray's origin side, as Cycles shades two-sided), uv (K, 2), triangle
    (K,), material id (K,), back (K,) whether the ray hit the back face;
    terminator (K, 3) the shadow-terminator offset (terminator_offsets) and
    terminator_cutoff (K,) its object's cutoff (0: off)."""
    position: np.ndarray
    normal: np.ndarray
    geometric_normal: np.ndarray
    uv: np.ndarray
    triangle: np.ndarray
    material: np.ndarray
    back: np.ndarray
    terminator: np.ndarray
    terminator_cutoff: np.ndarray


def _dot(a, b):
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
    a = _dot(n2 - n0, v0 - v2)
    b = _dot(n2 - n1, v1 - v2)
    c = _dot(n1 - n0, v1 - v0)
    h = a * b0 * (b0 - 1.0) + (a + b + c) * b0 * b1 + b * b1 * (b1 - 1.0)
    front = _dot(n, ng) > 0
    sign = np.where(front, 1.0, -1.0)[:, None]  # the envelope on the side n points to
    lift = []
    for vi, ni, others in ((v0, n0, (v1, v2)), (v1, n1, (v0, v2)), (v2, n2, (v0, v1))):
        reach = np.maximum(np.maximum(_dot(sign * (others[0] - vi), ni),
                                      _dot(sign * (others[1] - vi), ni)), 0.0)
        lift.append(np.maximum(_dot(sign * (vi - p), ni) + reach, 0.0))
    envelope = np.minimum(np.minimum(lift[0], lift[1]), lift[2])
    h = np.where(front, np.maximum(envelope, 0.5 * h), np.minimum(-envelope, 0.5 * h))
    return n * h[:, None]


def surface_hits(geometry: Geometry, origins, directions, tri, t, u, v) -> SurfaceHits:
    """Attributes of hits (tri >= 0 for every row) of rays origins +
    t directions, with barycentrics (u, v) from the tracer."""
    uh, vh = u[:, None], v[:, None]
    w0 = 1.0 - uh - vh
    p = origins + directions * t[:, None]
    cn = geometry.corner_normals[tri].astype(np.float64)
    ns = w0 * cn[:, 0] + uh * cn[:, 1] + vh * cn[:, 2]
    ns /= np.maximum(np.linalg.norm(ns, axis=1, keepdims=True), 1e-30)
    ng = geometry.geometric_normals[tri]
    # Two-sided shading, as Cycles: flip both normals towards the ray's origin.
    back = np.einsum("ij,ij->i", ng, directions) > 0
    ng = np.where(back[:, None], -ng, ng)
    ns = np.where(back[:, None], -ns, ns)
    # Keep the shading normal in the visible hemisphere of the geometric one.
    ns = np.where((np.einsum("ij,ij->i", ns, directions) > 0)[:, None], ng, ns)
    uvc = geometry.uvs[tri].astype(np.float64)
    uv = w0 * uvc[:, 0] + uh * uvc[:, 1] + vh * uvc[:, 2]
    cutoff = geometry.tri_terminator[tri].astype(np.float64)
    terminator = np.zeros_like(p)
    on = np.nonzero(cutoff > 0)[0]
    if len(on):
        terminator[on] = terminator_offsets(geometry, tri[on], u[on], v[on], ng[on])
    return SurfaceHits(p, ns, ng, uv, tri, geometry.tri_material[tri], back, terminator,
                       cutoff)
