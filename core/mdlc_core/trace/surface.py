"""Surface attributes at ray hits, shared by eye rays and light paths."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import Geometry


@dataclass
class SurfaceHits:
    """K hits: position, shading normal and geometric normal (both facing
    the ray's origin side, as Cycles shades two-sided), uv (K, 2), triangle
    (K,), material id (K,), back (K,) whether the ray hit the back face,
    bary (K, 2) the barycentrics (u, v) of corners 1 and 2, incoming (K, 3)
    the unit direction back along the ray, distance (K,) metres."""
    position: np.ndarray
    normal: np.ndarray
    geometric_normal: np.ndarray
    uv: np.ndarray
    triangle: np.ndarray
    material: np.ndarray
    back: np.ndarray
    bary: np.ndarray | None = None
    incoming: np.ndarray | None = None
    distance: np.ndarray | None = None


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
    length = np.maximum(np.linalg.norm(directions, axis=1), 1e-300)
    return SurfaceHits(p, ns, ng, uv, tri, geometry.tri_material[tri], back,
                       np.stack([u, v], -1), -directions / length[:, None], t * length)
