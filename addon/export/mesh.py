"""Evaluated Blender mesh -> mdlc_core.Mesh, through foreach_get only."""
import numpy as np
from mdlc_core.scene import Mesh


def _get(collection, attr: str, count: int, dtype, width: int = 1) -> np.ndarray:
    out = np.empty(count * width, dtype)
    if count:
        collection.foreach_get(attr, out)
    return out.reshape(-1, width) if width > 1 else out


def export_mesh(me, name: str) -> Mesh:
    """Triangulate through loop_triangles; corner normals and the active
    render UV map per triangle corner; material_index per triangle."""
    nv = len(me.vertices)
    positions = _get(me.attributes["position"].data, "vector", nv, np.float32, 3)
    me.calc_loop_triangles()
    nt = len(me.loop_triangles)
    corner_of_tri = _get(me.loop_triangles, "loops", nt, np.int32, 3)
    nl = len(me.loops)
    corner_vert = _get(me.attributes[".corner_vert"].data, "value", nl, np.int32)
    triangles = corner_vert[corner_of_tri] if nt else np.zeros((0, 3), np.int32)
    normals = _get(me.corner_normals, "vector", len(me.corner_normals), np.float32, 3)
    corner_normals = normals[corner_of_tri] if nt else np.zeros((0, 3, 3), np.float32)
    slots = np.zeros(nt, np.int32)
    mat_attr = me.attributes.get("material_index")
    if mat_attr is not None and mat_attr.domain == "FACE" and nt:
        tri_poly = _get(me.loop_triangle_polygons, "value", nt, np.int32)
        face_mat = _get(mat_attr.data, "value", len(me.polygons), np.int32)
        slots = face_mat[tri_poly]
    uvs = None
    uv_layer = next((u for u in me.uv_layers if u.active_render), None)
    if uv_layer is not None and nt:
        uv = _get(uv_layer.uv, "vector", nl, np.float32, 2)
        uvs = uv[corner_of_tri]
    return Mesh(name=name, positions=positions, triangles=triangles.astype(np.int32),
                corner_normals=corner_normals, material_slots=slots, uvs=uvs)
