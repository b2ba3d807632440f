"""World-space triangle soup flattened from meshes and instances.

Each instance's mesh is transformed once per render; per-triangle arrays
index the result: tri_material (T,) global material id, corner_normals
(T, 3, 3) unit shading normals, uvs (T, 3, 2) or zeros, geometric_normals
(T, 3) unit, camera/shadow/holdout masks (T,), tri_terminator (T,) the
instance's shadow-terminator cutoff (Instance.shadow_terminator), tri_time (T,) the time
instant a triangle exists at (-1: always), tri_group (T,) the light group
(Scene.group_index) its emission counts in (-1: none); attributes (T, 3, C)
float32 the meshes' named attributes (Mesh.attributes) side by side, channel
ranges in attribute_channels {name: (first, width)}, zero where a mesh lacks
one, tangents turned into world space. An instance that does not move
is placed once; a moving one once per time instant, at its transform then.
Geometry.placed describes each placement (Placements), so that the ray
scenes can place one BVH per mesh by transforms (trace/tracer.py).

All instances of one mesh are transformed together, in chunks of about
CHUNK triangles (instances x triangles) so that the float64 temporaries stay
in the CPU cache: no Python loop runs per triangle or per instance.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..scene import Instance, Scene, at_instants


@dataclass
class Placements:
    """The K placed instances (trace.geometry.placements order): mesh (K,)
    index into Scene.meshes, matrix (K, 4, 4) object to world, tri_start
    and tri_count (K,) their rows of the Geometry's triangles, shared (K,)
    whether those rows are the mesh's own non-degenerate triangles
    (mesh_keep) in order, so that a BVH of the mesh placed by `matrix`
    finds them; mirrored (K,) (rows with corners reversed), time (K,) (-1:
    always), camera and shadow (K,) visibility; mesh_keep {mesh: (T,)
    bool} the triangles of each mesh that are not degenerate in its own
    coordinates."""
    mesh: np.ndarray
    matrix: np.ndarray
    tri_start: np.ndarray
    tri_count: np.ndarray
    shared: np.ndarray
    mirrored: np.ndarray
    time: np.ndarray
    camera: np.ndarray
    shadow: np.ndarray
    mesh_keep: dict
    boundary: np.ndarray | None = None

    def __post_init__(self):
        if self.boundary is None:
            self.boundary = np.zeros(len(self.mesh), bool)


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
    tri_terminator: np.ndarray
    tri_time: np.ndarray
    tri_group: np.ndarray
    dropped_triangles: int = 0
    placed: Placements | None = None
    attributes: np.ndarray | None = None
    attribute_channels: dict = field(default_factory=dict)

    @property
    def triangle_count(self) -> int:
        return len(self.triangles)


CHUNK = 1 << 15  # triangles per batch; float64 temporaries of ~1 MB each


def _unit_float32(v: np.ndarray) -> np.ndarray:
    """v / |v| over the last axis (zero vectors stay zero), computed in v's
    precision and stored as float32."""
    n = np.sqrt(np.einsum("...i,...i->...", v, v))
    return np.divide(v, np.where(n > 0, n, 1.0)[..., None], out=np.empty(v.shape, np.float32),
                     casting="same_kind")


def _cross_rows(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """u x v for (K, 3, T) arrays (components on axis 1); the arithmetic of
    np.cross, on contiguous rows."""
    out = np.empty(u.shape, np.result_type(u, v))
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        np.multiply(u[:, j], v[:, k], out=out[:, i])
        out[:, i] -= u[:, k] * v[:, j]
    return out


def _length_rows(v: np.ndarray) -> np.ndarray:
    """Euclidean length over axis 1 of (K, 3, T): (K, T)."""
    return np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1] + v[:, 2] * v[:, 2])


def _ranges(starts: np.ndarray, lengths: np.ndarray):
    """Concatenation of range(s, s + n) for each (s, n): a slice when it is
    one contiguous run, else an index array."""
    starts, lengths = starts[lengths > 0], lengths[lengths > 0]
    if len(starts) == 0:
        return slice(0, 0)
    if np.all(starts[1:] == starts[:-1] + lengths[:-1]):
        return slice(int(starts[0]), int(starts[0] + lengths.sum()))
    ends = np.cumsum(lengths)
    return np.arange(ends[-1]) + np.repeat(starts - (ends - lengths), lengths)


def _chunks(n_inst: int, n_tri: int):
    """(k0, k1, t0, t1): instance and triangle ranges of about CHUNK
    triangles, in instance-major order."""
    if n_tri <= CHUNK:
        step = max(1, CHUNK // n_tri)
        for k0 in range(0, n_inst, step):
            yield k0, min(k0 + step, n_inst), 0, n_tri
    else:
        for k0 in range(n_inst):
            for t0 in range(0, n_tri, CHUNK):
                yield k0, k0 + 1, t0, min(t0 + CHUNK, n_tri)


def _corners(p: np.ndarray, tri: np.ndarray):
    """World corners a, b, c (K, 3, T) of triangles tri (T, 3) on positions
    p (K, 3, V); cross = (b - a) x (c - a), area2 = |cross| (twice the area)
    and keep: finite and not degenerate relative to the coordinates'
    magnitude (float spacing), as (K, 3, T) and (K, T) arrays."""
    a, b, c = (np.take(p, tri[:, i], axis=2) for i in range(3))
    cross = _cross_rows(b - a, c - a)
    area2 = _length_rows(cross)
    scale = 1.0 + np.maximum(np.maximum(np.abs(a[:, 0]), np.abs(a[:, 1])), np.abs(a[:, 2]))
    keep = np.isfinite(area2) & (area2 > 1e-20 * np.square(scale))
    return a, b, c, cross, area2, keep


def _normal_matrices(linear: np.ndarray, mirrored: np.ndarray) -> np.ndarray:
    """(K, 3, 3) matrices N with n @ N parallel to inv(L)^T n, the shading
    normal transform of the linear part L: the transposed cofactor matrix
    (= det(L) inv(L)), sign-corrected for mirrored L. Unlike inv(L) it is
    defined for singular L too (an object scaled to zero along an axis)."""
    r0, r1, r2 = linear[:, 0], linear[:, 1], linear[:, 2]
    cofactor = np.stack([np.cross(r1, r2), np.cross(r2, r0), np.cross(r0, r1)], axis=1)
    return cofactor.transpose(0, 2, 1) * np.where(mirrored, -1.0, 1.0)[:, None, None]


class _MeshInstances:
    """One mesh and the scene instances that use it, in world space:
    positions p (K, 3, V) float64 (world = M @ [p, 1], metres) and the
    kept-triangle mask (K, T); object_keep (T,) the mask in the mesh's own
    coordinates (given, or computed) and shared (K,) the instances that
    keep exactly those."""

    def __init__(self, meshes: list, instances: list[Instance], mesh_index: int, ids: list[int],
                 object_keep: np.ndarray | None = None):
        self.index = mesh_index
        self.mesh = mesh = meshes[mesh_index]
        self.ids = np.asarray(ids, np.int64)
        self.instances = [instances[k] for k in ids]
        matrices = np.stack([np.asarray(i.matrix, np.float64) for i in self.instances])
        self.linear = matrices[:, :3, :3]
        self.tri = mesh.triangles.astype(np.int64)
        self.p = np.matmul(self.linear, mesh.positions.T.astype(np.float64))
        self.p += matrices[:, :3, 3, None]
        self.keep = np.empty((len(ids), len(self.tri)), bool)
        for k0, k1, t0, t1 in _chunks(len(ids), len(self.tri)):
            self.keep[k0:k1, t0:t1] = _corners(self.p[k0:k1], self.tri[t0:t1])[-1]
        if object_keep is None:
            own = mesh.positions.T.astype(np.float64)[None]
            object_keep = np.concatenate([_corners(own, self.tri[t0:t1])[-1][0]
                                          for _, _, t0, t1 in _chunks(1, len(self.tri))])
        self.object_keep = object_keep
        self.shared = (self.keep == self.object_keep[None, :]).all(axis=1)

    def material_table(self) -> tuple[np.ndarray, np.ndarray]:
        """(K, S) global material ids per slot, padded with -1, and (K,)
        the number of slots of each instance."""
        tables = [i.materials for i in self.instances]
        if all(t is tables[0] for t in tables):  # one shared table (the exporter's case)
            t = tables[0]
            table = np.full((1, max(1, len(t))), -1, np.int32)
            table[0, :len(t)] = t
            return (np.broadcast_to(table, (len(tables), table.shape[1])),
                    np.full(len(tables), len(t), np.int64))
        lengths = np.array([len(t) for t in tables], np.int64)
        table = np.full((len(tables), max(1, int(lengths.max()))), -1, np.int32)
        for row, t in zip(table, tables):
            row[:len(t)] = t
        return table, lengths


class _Output:
    """The Geometry arrays, preallocated, filled by `_MeshInstances` batches.
    tri_start / vertex_start (n_instances,): each instance's first triangle
    and vertex in scene order."""

    def __init__(self, n_vertices: int, n_triangles: int, channels: dict | None = None):
        self.channels = channels or {}
        width = sum(w for _, w in self.channels.values())
        self.attributes = np.zeros((n_triangles, 3, width), np.float32)
        self.vertices = np.empty((n_vertices, 3), np.float32)
        self.triangles = np.empty((n_triangles, 3), np.int64)
        self.geometric_normals = np.empty((n_triangles, 3), np.float64)
        self.corner_normals = np.empty((n_triangles, 3, 3), np.float32)
        self.uvs = np.empty((n_triangles, 3, 2), np.float32)
        self.tri_material = np.empty(n_triangles, np.int32)


def _write_instances(group: _MeshInstances, out: _Output, tri_start: np.ndarray,
                     vertex_start: np.ndarray) -> None:
    """Fill out's rows of every instance of one mesh. Mirrored instances
    (det < 0) reverse each triangle's corners, so the geometric normal
    (b - a) x (c - a) stays on the shading side; shading normals are
    transformed by the inverse transpose and renormalised."""
    mesh, tri, keep = group.mesh, group.tri, group.keep
    kept = keep.sum(axis=1)
    live = kept > 0
    mirrored = np.linalg.det(group.linear) < 0
    normal_matrix = _normal_matrices(group.linear, mirrored)
    table, n_slots = group.material_table()
    slots = np.minimum(np.maximum(mesh.material_slots, 0)[None, :],
                       np.maximum(n_slots - 1, 0)[:, None])
    # Vertices: each kept instance's whole vertex array, non-finite -> 0.
    v_rows = _ranges(vertex_start[group.ids[live]], np.full(int(live.sum()), len(mesh.positions)))
    world = np.nan_to_num(group.p[live], nan=0.0, posinf=0.0, neginf=0.0)
    out.vertices[v_rows] = world.transpose(0, 2, 1).reshape(-1, 3)

    before = 0  # kept triangles of instance k0 in its earlier chunks (big meshes only)
    for k0, k1, t0, t1 in _chunks(len(group.ids), len(tri)):
        sel = keep[k0:k1, t0:t1]
        n_sel = sel.sum(axis=1)
        before = before if t0 else 0
        rows = _ranges(tri_start[group.ids[k0:k1]] + before, n_sel)  # output rows
        before += int(n_sel[0])
        if not n_sel.any():
            continue
        every = bool(sel.all())
        kb, tb = k1 - k0, t1 - t0

        def select(x):
            """(kb, tb, ...) -> kept triangles, instance-major."""
            return x.reshape(-1, *x.shape[2:]) if every else x[sel]

        mir = mirrored[k0:k1]
        flip = mir.any()
        a, b, c, cross, area2, _ = _corners(group.p[k0:k1], tri[t0:t1])
        geometric = cross / np.where(area2 > 0, area2, 1.0)[:, None]
        if flip:
            # Corners (c, b, a): the normal of (b - c) x (a - c).
            am, bm, cm = a[mir], b[mir], c[mir]
            flipped = _cross_rows(bm - cm, am - cm)
            length = _length_rows(flipped)
            geometric[mir] = flipped / np.where(length > 0, length, 1.0)[:, None]
        out.geometric_normals[rows] = select(geometric.transpose(0, 2, 1))

        triangles = np.broadcast_to(tri[t0:t1], (kb, tb, 3))
        normals = np.matmul(mesh.corner_normals[t0:t1].reshape(-1, 3).astype(np.float64),
                            normal_matrix[k0:k1])
        normals = normals.reshape(kb, tb, 3, 3)
        uvs = np.broadcast_to(mesh.uvs[t0:t1], (kb, tb, 3, 2)) if mesh.uvs is not None else None
        if flip:
            triangles = triangles.copy()
            triangles[mir] = triangles[mir][:, :, ::-1]
            normals[mir] = normals[mir][:, :, ::-1]
            if uvs is not None:
                uvs = uvs.copy()
                uvs[mir] = uvs[mir][:, :, ::-1]
        shift = vertex_start[group.ids[k0:k1]][:, None, None]
        out.triangles[rows] = select(triangles + shift)
        out.corner_normals[rows] = _unit_float32(select(normals))
        out.uvs[rows] = select(uvs) if uvs is not None else 0.0
        for name, (first, width) in out.channels.items():
            values = mesh.attributes.get(name)
            if values is None:
                continue
            values = np.broadcast_to(values[t0:t1], (kb, tb, 3, width))
            if name.startswith("tangent:"):
                turned = np.matmul(values[0, ..., :3].reshape(-1, 3).astype(np.float64)[None],
                                   group.linear[k0:k1].transpose(0, 2, 1))
                values = np.concatenate([turned.reshape(kb, tb, 3, 3),
                                         np.broadcast_to(values[..., 3:], (kb, tb, 3, 1))], -1)
            if flip:
                values = values.copy()
                values[mir] = values[mir][:, :, ::-1]
            out.attributes[rows, :, first:first + width] = select(values)
        out.tri_material[rows] = select(np.take_along_axis(table[k0:k1], slots[k0:k1, t0:t1],
                                                           axis=1))


def _empty_geometry(dropped: int) -> Geometry:
    none = np.zeros(0, bool)
    placed = Placements(np.zeros(0, np.int64), np.zeros((0, 4, 4)), np.zeros(0, np.int64),
                        np.zeros(0, np.int64), none, none, np.zeros(0, np.int32), none, none, {})
    return Geometry(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int64), np.zeros((0, 3)),
                    np.zeros((0, 3, 3), np.float32), np.zeros((0, 3, 2), np.float32),
                    np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0, bool),
                    np.zeros(0, bool), np.zeros(0, bool), np.zeros(0, np.float32),
                    np.zeros(0, np.int32), np.zeros(0, np.int32), dropped, placed)


def build_geometry(scene: Scene, previous: tuple[Scene, Geometry] | None = None) -> Geometry:
    """Flatten every instance into world space. Triangles with non-finite or
    coincident vertices (zero area) are dropped and counted.

    Output order is scene order: each instance with a kept triangle
    contributes its mesh's whole vertex array (world space, metres; non-finite
    coordinates set to 0) and its kept triangles, in mesh order.

    previous: (scene, its Geometry) of an earlier build. When the two
    scenes differ only in instance transforms that keep every instance's
    triangle count, the earlier arrays are copied and only the moved
    instances' rows are written again (the same arrays a full build gives).
    """
    placed, inst_time = placements(scene)
    if previous is not None:
        moved = _moved_only(scene, placed, inst_time, *previous)
        if moved is not None:
            return moved
    groups = _mesh_groups(scene, placed, range(len(placed)))
    # Per placed instance: kept triangles and vertices (0 if none is kept).
    n_inst = len(placed)
    kept = np.zeros(n_inst, np.int64)
    n_vert = np.zeros(n_inst, np.int64)
    for g in groups:
        kept[g.ids] = g.keep.sum(axis=1)
        n_vert[g.ids] = np.where(kept[g.ids] > 0, len(g.mesh.positions), 0)
    dropped = sum(g.keep.size for g in groups) - int(kept.sum())
    if kept.sum() == 0:
        return _empty_geometry(dropped)
    tri_start = np.cumsum(kept) - kept
    vertex_start = np.cumsum(n_vert) - n_vert
    out = _Output(int(n_vert.sum()), int(kept.sum()), attribute_channels(scene, groups))
    with np.errstate(invalid="ignore", over="ignore"):
        for g in groups:
            _write_instances(g, out, tri_start, vertex_start)
    tri_instance = np.repeat(np.arange(n_inst, dtype=np.int32), kept)
    boundary, bare = _volume_flags(scene, placed)
    flags = np.array([(i.visible_camera, i.visible_shadow, i.holdout)
                      for i in placed], bool).reshape(-1, 3)
    flags[bare, :2] = False
    terminator = np.array([i.shadow_terminator for i in placed], np.float32)
    group = np.array([scene.group_index(i.lightgroup) for i in placed], np.int32)
    shared = np.zeros(n_inst, bool)
    for g in groups:
        shared[g.ids] = g.shared
    matrices = np.stack([np.asarray(i.matrix, np.float64) for i in placed])
    placements_ = Placements(
        mesh=np.array([i.mesh for i in placed], np.int64), matrix=matrices,
        tri_start=tri_start, tri_count=kept, shared=shared,
        mirrored=np.linalg.det(matrices[:, :3, :3]) < 0, time=inst_time,
        camera=flags[:, 0], shadow=flags[:, 1],
        mesh_keep={g.index: g.object_keep for g in groups}, boundary=boundary)
    return Geometry(
        vertices=out.vertices, triangles=out.triangles,
        geometric_normals=out.geometric_normals, corner_normals=out.corner_normals,
        uvs=out.uvs, tri_material=out.tri_material, tri_instance=tri_instance,
        camera_mask=flags[tri_instance, 0], shadow_mask=flags[tri_instance, 1],
        holdout_mask=flags[tri_instance, 2], tri_terminator=terminator[tri_instance],
        tri_time=inst_time[tri_instance], tri_group=group[tri_instance],
        dropped_triangles=dropped, placed=placements_, attributes=out.attributes,
        attribute_channels=out.channels)


def attribute_channels(scene: Scene, groups) -> dict:
    """{name: (first channel, width)} over the attributes of the placed
    meshes, in name order."""
    widths = {}
    for g in groups:
        for name, values in g.mesh.attributes.items():
            widths[name] = max(widths.get(name, 0), values.shape[-1])
    channels, first = {}, 0
    for name in sorted(widths):
        channels[name] = (first, widths[name])
        first += widths[name]
    return channels


def _volume_flags(scene: Scene, placed: list[Instance]) -> tuple[np.ndarray, np.ndarray]:
    """Per placement: whether a material of it holds a medium, and whether
    all of them are volumes without a surface (the instance is only a
    medium's boundary)."""
    mats = scene.materials

    def slots(inst):
        return [mats[m] for m in inst.materials if 0 <= m < len(mats)]
    boundary = np.array([any(m.volume >= 0 for m in slots(i)) for i in placed], bool)
    bare = np.array([bool(slots(i)) and all(m.volume >= 0 and not m.surface for m in slots(i))
                     for i in placed], bool)
    return boundary.reshape(-1), bare.reshape(-1)


def _mesh_groups(scene: Scene, placed: list[Instance], ids, mesh_keep: dict | None = None
                 ) -> list[_MeshInstances]:
    """The placements `ids` with triangles, grouped by mesh (first use
    first); mesh_keep: the meshes' object_keep masks, when known."""
    by_mesh: dict[int, list[int]] = {}
    for k in ids:
        if scene.meshes[placed[k].mesh].triangle_count:
            by_mesh.setdefault(placed[k].mesh, []).append(k)
    with np.errstate(invalid="ignore", over="ignore"):  # NaN / inf input is dropped
        return [_MeshInstances(scene.meshes, placed, m, k, (mesh_keep or {}).get(m))
                for m, k in by_mesh.items()]


def _same_except_matrix(a: Instance, b: Instance) -> bool:
    return (a.mesh == b.mesh and np.array_equal(a.materials, b.materials)
            and (a.visible_camera, a.visible_shadow, a.holdout, a.shadow_terminator,
                 a.lightgroup) == (b.visible_camera, b.visible_shadow, b.holdout,
                                   b.shadow_terminator, b.lightgroup))


def _moved_only(scene: Scene, placed: list[Instance], inst_time: np.ndarray,
                old_scene: Scene, old: Geometry) -> Geometry | None:
    """build_geometry by rewriting only the placements whose matrix changed
    since (old_scene, old); None when anything else changed (a mesh, a
    material, a flag, a triangle count)."""
    old_placed, old_time = placements(old_scene)
    pl = old.placed
    if (len(placed) != len(old_placed) or not np.array_equal(inst_time, old_time)
            or scene.light_groups != old_scene.light_groups or pl is None):
        return None
    moved = []
    for k, (a, b) in enumerate(zip(placed, old_placed)):
        if scene.meshes[a.mesh] is not old_scene.meshes[b.mesh] or not _same_except_matrix(a, b):
            return None
        if not np.array_equal(a.matrix, b.matrix):
            moved.append(k)
    groups = _mesh_groups(scene, placed, moved, pl.mesh_keep)
    for g in groups:
        if not np.array_equal(g.keep.sum(axis=1), pl.tri_count[g.ids]):
            return None  # a moved instance gained or lost triangles: the rows shift
    n_vert = np.array([len(scene.meshes[i.mesh].positions) for i in placed], np.int64)
    n_vert = np.where(pl.tri_count > 0, n_vert, 0)
    out = _Output(0, 0, old.attribute_channels)
    for name in vars(out):
        if name != "channels":
            setattr(out, name, getattr(old, name).copy())
    with np.errstate(invalid="ignore", over="ignore"):
        for g in groups:
            _write_instances(g, out, pl.tri_start, np.cumsum(n_vert) - n_vert)
    placed_ = replace(pl, matrix=pl.matrix.copy(), shared=pl.shared.copy(),
                      mirrored=pl.mirrored.copy())
    for g in groups:
        placed_.matrix[g.ids] = [np.asarray(placed[k].matrix, np.float64) for k in g.ids]
        placed_.shared[g.ids] = g.shared
        placed_.mirrored[g.ids] = np.linalg.det(g.linear) < 0
    return replace(old, vertices=out.vertices, triangles=out.triangles,
                   geometric_normals=out.geometric_normals, corner_normals=out.corner_normals,
                   uvs=out.uvs, tri_material=out.tri_material, placed=placed_,
                   attributes=out.attributes)


def placements(scene: Scene) -> tuple[list[Instance], np.ndarray]:
    """The instances as placed in the world: a static one as it is, a moving
    one once per time instant at its transform then; and the time instant
    of each (-1: static)."""
    pairs = [pair for inst in scene.instances for pair in at_instants(inst)]
    placed = [inst for _, inst in pairs]
    times = [t for t, _ in pairs]
    return placed, np.array(times, np.int32)
