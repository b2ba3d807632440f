"""Evaluated Blender mesh -> mdlc_core.Mesh, through foreach_get only (plus
one validated direct read of the triangulation, see `_corner_tris`)."""
import ctypes

import numpy as np
from mdlc_core.scene import Mesh


def _get(collection, attr: str, count: int, dtype, width: int = 1) -> np.ndarray:
    out = np.empty(count * width, dtype)
    if count:
        collection.foreach_get(attr, out)
    return out.reshape(-1, width) if width > 1 else out


def _corner_tris(me, nt: int) -> np.ndarray:
    """(nt, 3) int32 corner (loop) indices of each loop triangle.

    `loop_triangles.foreach_get("loops")` goes through RNA per element
    (about 0.2 s per million triangles). The triangles are one contiguous
    int3 array in Blender (Mesh::corner_tris()), which the RNA items point
    into, so they are copied straight from there when the item addresses
    and a few sampled values confirm that layout; otherwise foreach_get.
    """
    tris = me.loop_triangles
    if nt >= 2:
        base = tris[0].as_pointer()
        if base and tris[nt - 1].as_pointer() == base + 12 * (nt - 1):
            raw = (ctypes.c_int32 * (3 * nt)).from_address(base)
            out = np.frombuffer(raw, np.int32).reshape(nt, 3).copy()
            if all(tuple(tris[i].loops) == tuple(out[i]) for i in (0, nt // 2, nt - 1)):
                return out
    return _get(tris, "loops", nt, np.int32, 3)


def flat_normals(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Unit normals (K, 3) of triangles (K, 3) from their corners' winding
    (zero for degenerate ones, which the core drops)."""
    p = positions[triangles].astype(np.float64)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return (n / np.where(length > 0, length, 1.0)).astype(np.float32)


def export_mesh(me, name: str, tangents: bool = False, report=None) -> Mesh | None:
    """Triangulate through loop_triangles; corner normals and the active
    render UV map per triangle corner; material_index per triangle; every
    UV map and colour attribute as named attributes (Mesh.attributes), and
    with `tangents` each UV map's MikkTSpace tangents (Normal Map).

    Triangles of flat-shaded faces (the `sharp_face` attribute) get their
    own facet normal at every corner, as Cycles shades them: Blender's
    corner normals hold the polygon's normal there, which differs from
    each triangle's when a quad is not planar."""
    nv = len(me.vertices)
    if nv == 0 or len(me.polygons) == 0:
        return None  # nothing to render (empty mesh, or only edges and points)
    positions = _get(me.attributes["position"].data, "vector", nv, np.float32, 3)
    me.calc_loop_triangles()
    nt = len(me.loop_triangles)
    if nt == 0:
        return Mesh(name=name, positions=positions, triangles=np.zeros((0, 3), np.int32),
                    corner_normals=np.zeros((0, 3, 3), np.float32),
                    material_slots=np.zeros(0, np.int32), uvs=None)
    # Per-corner arrays are gathered with np.take (several times faster
    # than fancy indexing for row gathers).
    corner_of_tri = _corner_tris(me, nt).astype(np.intp)
    nl = len(me.loops)
    corner_vert = _get(me.attributes[".corner_vert"].data, "value", nl, np.int32)
    triangles = np.take(corner_vert, corner_of_tri)
    normals = _get(me.corner_normals, "vector", len(me.corner_normals), np.float32, 3)
    corner_normals = np.take(normals, corner_of_tri, axis=0)
    tri_poly = None
    sharp = me.attributes.get("sharp_face")
    if sharp is not None and sharp.domain == "FACE":
        tri_poly = _get(me.loop_triangle_polygons, "value", nt, np.int32)
        flat = np.take(_get(sharp.data, "value", len(me.polygons), bool), tri_poly)
        if flat.any():
            corner_normals[flat] = flat_normals(positions, triangles[flat])[:, None, :]
    slots = np.zeros(nt, np.int32)
    mat_attr = me.attributes.get("material_index")
    if mat_attr is not None and mat_attr.domain == "FACE":
        if tri_poly is None:
            tri_poly = _get(me.loop_triangle_polygons, "value", nt, np.int32)
        face_mat = _get(mat_attr.data, "value", len(me.polygons), np.int32)
        slots = np.take(face_mat, tri_poly)
    uvs = None
    uv_layer = next((u for u in me.uv_layers if u.active_render), None)
    if uv_layer is not None:
        uv = _get(uv_layer.uv, "vector", nl, np.float32, 2)
        uvs = np.take(uv, corner_of_tri, axis=0)
    attributes = _attributes(me, corner_of_tri, nl, tangents, report, name)
    texspace = None
    if not getattr(me, "use_auto_texspace", True):
        texspace = (np.array(me.texspace_location, np.float64),
                    np.array(me.texspace_size, np.float64))
    return Mesh(name=name, positions=positions, triangles=triangles,
                corner_normals=corner_normals, material_slots=slots, uvs=uvs,
                attributes=attributes, texspace=texspace)


def _attributes(me, corner_of_tri, nl: int, tangents: bool, report, name: str) -> dict:
    """Per-corner attributes (T, 3, width) float32 by Mesh.attributes' names
    (the active render UV map is Mesh.uvs, not repeated here)."""
    out = {}
    for layer in me.uv_layers:
        uv = _get(layer.uv, "vector", nl, np.float32, 2)
        out[f"uv:{layer.name}"] = np.take(uv, corner_of_tri, axis=0)
    colors = me.color_attributes
    corner_vert = None
    for i, attr in enumerate(colors):
        n = len(attr.data)
        values = _get(attr.data, "color", n, np.float32, 4)
        if attr.domain == "POINT":
            if corner_vert is None:
                corner_vert = _get(me.attributes[".corner_vert"].data, "value", nl, np.int32)
            values = values[corner_vert]
        elif attr.domain != "CORNER":
            continue
        out[f"color:{attr.name}"] = np.take(values, corner_of_tri, axis=0)
        if i == colors.render_color_index:
            out["color:"] = out[f"color:{attr.name}"]
    if tangents:
        active = next((u for u in me.uv_layers if u.active_render), None)
        for layer in me.uv_layers:
            try:
                me.calc_tangents(uvmap=layer.name)
            except RuntimeError as e:
                if report is not None:
                    report.warn(f"Mesh '{name}': no tangents for UV map '{layer.name}' ({e}); "
                                "its Normal Map renders the unperturbed normal")
                break
            t = _get(me.loops, "tangent", nl, np.float32, 3)
            sign = _get(me.loops, "bitangent_sign", nl, np.float32)
            values = np.concatenate([t, sign[:, None]], axis=1)
            out[f"tangent:{layer.name}"] = np.take(values, corner_of_tri, axis=0)
            if layer == active:
                out["tangent:"] = out[f"tangent:{layer.name}"]
        me.free_tangents()
    return out
