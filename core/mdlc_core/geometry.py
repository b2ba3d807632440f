"""World-space triangle soup flattened from meshes and instances.

Each instance's mesh is transformed once per render; per-triangle arrays
index the result: tri_material (T,) global material id, corner_normals
(T, 3, 3) unit shading normals, uvs (T, 3, 2) or zeros, geometric_normals
(T, 3) unit, camera/shadow/holdout masks (T,).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scene import Scene


@dataclass
class Geometry:
    vertices: np.ndarray
    triangles: np.ndarray
    geometric_normals: np.ndarray
    corner_normals: np.ndarray
    uvs: np.ndarray
    tri_material: np.ndarray
    tri_instance: np.ndarray
    camera_mask: np.ndarray
    shadow_mask: np.ndarray
    holdout_mask: np.ndarray
    dropped_triangles: int = 0

    @property
    def triangle_count(self) -> int:
        return len(self.triangles)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        if len(self.vertices) == 0:
            return np.zeros(3), np.zeros(3)
        used = self.vertices[self.triangles.ravel()] if len(self.triangles) else self.vertices
        return used.min(axis=0).astype(np.float64), used.max(axis=0).astype(np.float64)


def _normalise(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def build_geometry(scene: Scene) -> Geometry:
    """Flatten every instance into world space. Triangles with non-finite or
    coincident vertices (zero area) are dropped and counted."""
    verts, tris, cn, uvs, mats, inst_ids, cam, sha, hold = ([] for _ in range(9))
    offset = 0
    dropped = 0
    for k, inst in enumerate(scene.instances):
        mesh = scene.meshes[inst.mesh]
        if mesh.triangle_count == 0:
            continue
        m = np.asarray(inst.matrix, np.float64)
        p = mesh.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
        t = mesh.triangles.astype(np.int64)
        a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
        cross = np.cross(b - a, c - a)
        area2 = np.linalg.norm(cross, axis=1)
        good = np.isfinite(area2) & (area2 > 1e-20 * (1.0 + np.abs(a).max(axis=1)) ** 2)
        dropped += int((~good).sum())
        if not good.any():
            continue
        t = t[good]
        normal_matrix = np.linalg.inv(m[:3, :3]).T
        if np.linalg.det(m[:3, :3]) < 0:
            # Mirrored instance: keep the geometric normal on the shading side.
            t = t[:, ::-1]
            corner = mesh.corner_normals[good][:, ::-1]
            uv = mesh.uvs[good][:, ::-1] if mesh.uvs is not None else None
        else:
            corner = mesh.corner_normals[good]
            uv = mesh.uvs[good] if mesh.uvs is not None else None
        verts.append(np.nan_to_num(p, nan=0.0, posinf=0.0, neginf=0.0))
        tris.append(t + offset)
        offset += len(p)
        cn.append(_normalise(corner.astype(np.float64) @ normal_matrix.T).astype(np.float32))
        uvs.append(uv.astype(np.float32) if uv is not None else np.zeros((len(t), 3, 2), np.float32))
        slots = np.clip(mesh.material_slots[good], 0, max(0, len(inst.materials) - 1))
        mats.append(inst.materials[slots].astype(np.int32) if len(inst.materials)
                    else np.full(len(t), -1, np.int32))
        n = len(t)
        inst_ids.append(np.full(n, k, np.int32))
        cam.append(np.full(n, inst.visible_camera))
        sha.append(np.full(n, inst.visible_shadow))
        hold.append(np.full(n, inst.holdout))
    if not tris:
        z3 = np.zeros((0, 3))
        return Geometry(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int64), z3,
                        np.zeros((0, 3, 3), np.float32), np.zeros((0, 3, 2), np.float32),
                        np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0, bool),
                        np.zeros(0, bool), np.zeros(0, bool), dropped)
    vertices = np.concatenate(verts)
    triangles = np.concatenate(tris)
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    return Geometry(
        vertices=vertices.astype(np.float32), triangles=triangles,
        geometric_normals=_normalise(np.cross(b - a, c - a)),
        corner_normals=np.concatenate(cn), uvs=np.concatenate(uvs),
        tri_material=np.concatenate(mats), tri_instance=np.concatenate(inst_ids),
        camera_mask=np.concatenate(cam), shadow_mask=np.concatenate(sha),
        holdout_mask=np.concatenate(hold), dropped_triangles=dropped)
