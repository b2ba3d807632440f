"""Per-point inputs of shader programs for a batch of surface points: the
interpolated attributes, object and generated coordinates, object info
and the bump differentials, computed only when a program of the batch
reads them (ShaderProgram.needs)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..trace.geometry import Geometry
from .program import NEEDS_ATTRIBUTES, NEEDS_BUMP, NEEDS_INFO, NEEDS_OBJECT

BUMP_SCALE = 1e-3  # bump differential, metres per metre of ray length


@dataclass
class PointInputs:
    """Arrays of run_programs for n points (kernel.py)."""
    P: np.ndarray
    N: np.ndarray
    Ng: np.ndarray
    I: np.ndarray
    back: np.ndarray
    smooth: np.ndarray
    attr: np.ndarray
    dattr: np.ndarray
    obj: np.ndarray
    dobj: np.ndarray
    gen: np.ndarray
    dgen: np.ndarray
    dP: np.ndarray
    info: np.ndarray


def attribute_channel(geometry: Geometry, name: str) -> int:
    """The first channel of a named attribute in PointInputs.attr, -1 if
    no mesh has it: channels 0-1 are the active UV map ("uv:"), then the
    Geometry's attribute channels."""
    if name == "uv:":
        return 0
    if name.startswith("any:"):  # the Attribute node: a colour, UV or other attribute
        for kind in ("color:", "uv:", "attr:"):
            found = attribute_channel(geometry, kind + name[4:])
            if found >= 0:
                return found
        return -1
    first = geometry.attribute_channels.get(name)
    return -1 if first is None else 2 + first[0]


def _frame(n: np.ndarray):
    """Two unit tangents (K, 3) with t1 x t2 = n."""
    helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    t1 = np.cross(helper, n)
    t1 /= np.maximum(np.linalg.norm(t1, axis=1, keepdims=True), 1e-30)
    return t1, np.cross(n, t1)


@dataclass
class ObjectSpaces:
    """Per placement (Geometry.placed): inverse (K, 4, 4) world to object,
    and the texture space of its mesh, location and size (K, 3) (object
    space; Generated = (object - (location - size)) / (2 size))."""
    inverse: np.ndarray
    location: np.ndarray
    size: np.ndarray


def object_spaces(geometry: Geometry, meshes: list) -> ObjectSpaces:
    """The ObjectSpaces of a geometry's placements (meshes: Scene.meshes)."""
    placed = geometry.placed
    loc, size = _texspaces(meshes)
    return ObjectSpaces(np.linalg.inv(placed.matrix), loc[placed.mesh], size[placed.mesh])


def _texspaces(meshes: list):
    """(M, 3) location and size of each mesh's texture space."""
    loc, size = np.zeros((len(meshes), 3)), np.ones((len(meshes), 3))
    for i, m in enumerate(meshes):
        if m.texspace is not None:
            loc[i], size[i] = m.texspace
        elif len(m.positions):
            p = m.positions[np.isfinite(m.positions).all(axis=1)].astype(np.float64)
            if len(p):
                lo, hi = p.min(axis=0), p.max(axis=0)
                loc[i], size[i] = (lo + hi) / 2, (hi - lo) / 2
    return loc, np.where(np.abs(size) < 1e-6, 1e-6, size)


def point_inputs(geometry: Geometry, spaces: ObjectSpaces | None, tri: np.ndarray,
                 bary: np.ndarray,
                 position: np.ndarray, normal: np.ndarray, gnormal: np.ndarray,
                 incoming: np.ndarray, back: np.ndarray, distance: np.ndarray,
                 needs: frozenset) -> PointInputs:
    """Inputs at K points on triangles tri (K,) with barycentrics bary
    (K, 2); normal and gnormal face `incoming` (towards the viewer);
    distance (K,) the ray length (the bump differentials' scale); spaces
    (object_spaces) when a program reads object coordinates."""
    k = len(tri)
    u, v = bary[:, :1], bary[:, 1:]
    w0 = 1.0 - u - v
    cn = geometry.corner_normals[tri].astype(np.float64)
    smooth = w0 * cn[:, 0] + u * cn[:, 1] + v * cn[:, 2]
    empty2 = np.zeros((k, 2, 0))
    c = 2 + (geometry.attributes.shape[-1] if geometry.attributes is not None else 0)
    attr = np.zeros((k, c))
    if NEEDS_ATTRIBUTES in needs:
        uvc = geometry.uvs[tri].astype(np.float64)
        attr[:, :2] = w0 * uvc[:, 0] + u * uvc[:, 1] + v * uvc[:, 2]
        if c > 2:
            ac = geometry.attributes[tri].astype(np.float64)
            attr[:, 2:] = w0 * ac[:, 0] + u * ac[:, 1] + v * ac[:, 2]
    bump = NEEDS_BUMP in needs
    dP = np.zeros((k, 2, 3))
    dattr = np.zeros((k, 2, c)) if bump else empty2
    if bump:
        eps = BUMP_SCALE * np.maximum(distance, 1e-6)[:, None]
        t1, t2 = _frame(normal)
        dP[:, 0], dP[:, 1] = t1 * eps, t2 * eps
        corners = geometry.vertices[geometry.triangles[tri]].astype(np.float64)
        e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
        g11, g12, g22 = (np.einsum("ij,ij->i", e1, e1), np.einsum("ij,ij->i", e1, e2),
                         np.einsum("ij,ij->i", e2, e2))
        det = np.where(np.abs(g11 * g22 - g12 * g12) > 1e-300, g11 * g22 - g12 * g12, 1e-300)
        uvc = geometry.uvs[tri].astype(np.float64)
        values = uvc if c == 2 else np.concatenate(
            [uvc, geometry.attributes[tri].astype(np.float64)], -1)
        for side in range(2):
            r1, r2 = np.einsum("ij,ij->i", e1, dP[:, side]), np.einsum("ij,ij->i", e2, dP[:, side])
            b1 = (g22 * r1 - g12 * r2) / det
            b2 = (g11 * r2 - g12 * r1) / det
            dattr[:, side] = ((values[:, 1] - values[:, 0]) * b1[:, None]
                              + (values[:, 2] - values[:, 0]) * b2[:, None])
    obj = gen = np.zeros((k, 3))
    dobj = dgen = np.zeros((k, 2, 3))
    info = np.zeros((k, 5))
    placed = geometry.placed
    if placed is not None and len(placed.matrix) and k:
        inst = geometry.tri_instance[tri]
        if NEEDS_INFO in needs:
            info[:, :3] = placed.matrix[inst, :3, 3]
            info[:, 3] = _object_random(inst)
        if NEEDS_OBJECT in needs:
            inverse = spaces.inverse[inst]
            obj = np.einsum("kij,kj->ki", inverse[:, :3, :3], position) + inverse[:, :3, 3]
            loc, size = spaces.location[inst], spaces.size[inst]
            gen = (obj - (loc - size)) / (2.0 * size)
            if bump:
                dobj = np.einsum("kij,ksj->ksi", inverse[:, :3, :3], dP)
                dgen = dobj / (2.0 * size[:, None, :])
    return PointInputs(position, normal, gnormal, incoming, back, smooth, attr, dattr,
                       obj, dobj, gen, dgen, dP, info)


def _object_random(inst: np.ndarray) -> np.ndarray:
    """Object Info's Random in [0, 1): a hash of the placement index."""
    h = (inst.astype(np.uint64) + np.uint64(0x9E3779B9)) * np.uint64(0xBF58476D1CE4E5B9)
    h ^= h >> np.uint64(31)
    return (h >> np.uint64(11)).astype(np.float64) / 2.0 ** 53
