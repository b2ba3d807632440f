"""The ray scenes (trace/tracer.py, trace/embree.py): one BVH per mesh
placed by instance transforms finds the same hits as one flat BVH of the
world-space triangles (embreex's own scene, the reference), for plain,
mirrored, squashed (degenerate once placed: a world-space BVH of its own),
camera-invisible and moving instances; the barycentrics it returns locate
the hit on the Geometry row it names; and a Tracer built after an edit
that moved an instance reuses the mesh BVHs and answers as a fresh one."""
from dataclasses import replace

import numpy as np
import pytest
from embreex import mesh_construction, rtcore_scene

import mdlc_core as m
from mdlc_core.trace.geometry import _moved_only, build_geometry, placements
from mdlc_core.trace.tracer import Tracer
from scenes import box, icosphere, look_at, plane, translate


def instance_scene(time_instants=1):
    """A floor, spheres (one mirrored, one squashed flat along z so that
    some of its triangles become degenerate, one hidden from the camera)
    and boxes; with time instants, one sphere moves."""
    sc = m.Scene(camera=m.Camera(matrix=look_at((0, -8, 4), (0, 0, 0)), width=8, height=8))
    sc.meshes += [plane(20.0), icosphere(3, 0.6), box((-0.4, -0.4, 0), (0.4, 0.4, 0.8))]
    sc.materials.append(m.Material("grey"))
    sc.instances.append(m.Instance(0, np.eye(4), np.array([0])))
    mirrored = translate(-2, 0, 1) @ np.diag([-1.0, 1.0, 1.0, 1.0])
    squashed = translate(2, 0, 1) @ np.diag([1.0, 1.0, 0.0, 1.0])
    for matrix in (translate(0, 0, 1), mirrored, squashed, translate(0, 2, 1)):
        sc.instances.append(m.Instance(1, matrix, np.array([0])))
    sc.instances[-1] = replace(sc.instances[-1], visible_camera=False)
    for x in (-1.0, 1.0):
        sc.instances.append(m.Instance(2, translate(x, -2, 0), np.array([0])))
    if time_instants > 1:
        sc.time_instants = time_instants
        sc.instances[1] = replace(sc.instances[1], motion=np.stack(
            [translate(0.3 * t, 0, 1) for t in range(time_instants)]))
    return sc


def rays(n=20000, seed=0):
    rng = np.random.default_rng(seed)
    o = np.c_[rng.uniform(-4, 4, n), rng.uniform(-6, -3, n), rng.uniform(0.5, 4, n)]
    target = np.c_[rng.uniform(-3, 3, n), rng.uniform(-1, 3, n), rng.uniform(-0.2, 1.8, n)]
    d = target - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return o.astype(np.float32), d.astype(np.float32)


def flat_reference(g, mask, o, d, tmax):
    """embreex's flat scene of the world-space rows `mask`: (row, t)."""
    ids = np.nonzero(mask)[0]
    scene = rtcore_scene.EmbreeScene()
    mesh_construction.TriangleMesh(scene, g.vertices, g.triangles[ids].astype(np.int32))
    info = scene.run(o, d, dists=tmax.copy(), output=1)
    prim = info["primID"].astype(np.int64)
    hit = prim >= 0
    return np.where(hit, ids[np.maximum(prim, 0)], -1), np.where(hit, info["tfar"], np.inf)


def agree(prim, t, ref_prim, ref_t) -> float:
    """The share of rays whose hit is the reference's: the same row, or a
    coplanar one at the same distance (the squashed sphere's halves
    overlap)."""
    with np.errstate(invalid="ignore"):  # inf - inf where both miss
        tie = (prim >= 0) & (ref_prim >= 0) & (np.abs(t - ref_t) <= 1e-6 * ref_t)
    return float(np.mean((prim == ref_prim) | tie))


def test_placed_bvhs_find_the_flat_scene_hits():
    sc = instance_scene()
    g = build_geometry(sc)
    assert not g.placed.shared[3] and g.placed.shared[[1, 2, 4]].all()  # squashed: own BVH
    assert g.placed.mirrored[2]
    tracer = Tracer(g, sc.meshes)
    o, d = rays()
    tmax = np.full(len(o), 1e30, np.float32)
    for kind, mask, query in (("camera", g.camera_mask, tracer.intersect),
                              ("shadow", g.shadow_mask, tracer.intersect_light)):
        prim, t, u, v = query(o, d, tmax)
        ref_prim, ref_t = flat_reference(g, mask, o, d, tmax)
        same = agree(prim, t, ref_prim, ref_t)
        hit = (prim >= 0) & (prim == ref_prim)
        print(f"\n{kind}: {100 * same:.3f}% same hits, {hit.mean():.2%} hits")
        assert same > 0.9999 and hit.mean() > 0.3
        np.testing.assert_allclose(t[hit], ref_t[hit], rtol=1e-4, atol=1e-5)
        # The barycentrics locate the hit on the named row's corners.
        corners = g.vertices[g.triangles[prim[hit]]].astype(np.float64)
        point = ((1 - u[hit] - v[hit])[:, None] * corners[:, 0] + u[hit, None] * corners[:, 1]
                 + v[hit, None] * corners[:, 2])
        along = o[hit].astype(np.float64) + t[hit, None] * d[hit]
        assert np.abs(point - along).max() < 1e-4
        # Mirrored rows are found too.
        assert (g.tri_instance[prim[hit]] == 2).sum() > 100
    occluded = tracer.occluded(o, d, np.full(len(o), 6.0, np.float32))
    ref_prim, ref_t = flat_reference(g, g.shadow_mask, o, d, np.full(len(o), 1e30, np.float32))
    assert np.mean(occluded == (ref_t < 6.0)) > 0.999


def test_moving_instances_are_traced_at_their_instant():
    sc = instance_scene(time_instants=3)
    g = build_geometry(sc)
    tracer = Tracer(g, sc.meshes)
    o, d = rays(seed=1)
    tmax = np.full(len(o), 1e30, np.float32)
    for when in range(3):
        time = np.full(len(o), when, np.int32)
        prim, t, _, _ = tracer.intersect(o, d, tmax, time)
        mask = g.camera_mask & ((g.tri_time < 0) | (g.tri_time == when))
        ref_prim, ref_t = flat_reference(g, mask, o, d, tmax)
        assert agree(prim, t, ref_prim, ref_t) > 0.9999, when


def test_a_moved_instance_reuses_the_mesh_bvhs():
    sc = instance_scene()
    g = build_geometry(sc)
    first = Tracer(g, sc.meshes)
    moved = replace(sc, instances=sc.instances[:1] + [
        replace(sc.instances[1], matrix=translate(0.5, 0.5, 1.2))] + sc.instances[2:])
    g2 = build_geometry(moved)
    again = Tracer(g2, moved.meshes, previous=first)
    fresh = Tracer(g2, moved.meshes)
    assert again.bvhs.reused == len(fresh.bvhs.by_mesh) == 3 and fresh.bvhs.reused == 0
    o, d = rays(seed=2)
    tmax = np.full(len(o), 1e30, np.float32)
    a, b = again.intersect(o, d, tmax), fresh.intersect(o, d, tmax)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert np.mean(a[0] != first.intersect(o, d, tmax)[0]) > 0.005  # it did move


def _assert_same_geometry(a, b):
    for name in ("vertices", "triangles", "geometric_normals", "corner_normals", "uvs",
                 "tri_material", "tri_instance", "camera_mask", "shadow_mask", "tri_time"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name in ("matrix", "tri_start", "tri_count", "shared", "mirrored"):
        np.testing.assert_array_equal(getattr(a.placed, name), getattr(b.placed, name),
                                      err_msg=name)


@pytest.mark.parametrize("instants, k, matrix", [
    (1, 4, translate(0.5, 0.5, 1.2)),  # a plain move (the camera-hidden sphere)
    (1, 1, translate(0, 0, 1) @ np.diag([1.0, -1.0, 1.0, 1.0])),  # now mirrored
    (2, 5, translate(-1.0, -2.5, 0.3)),  # a box, while a sphere moves in time
    (1, 3, translate(2, 0, 1)),  # squashed no more: it gains triangles (a full build)
])
def test_a_moved_instance_rewrites_its_rows_as_a_full_build(instants, k, matrix):
    sc = instance_scene(time_instants=instants)
    g = build_geometry(sc)
    moved = replace(sc, instances=[replace(i, matrix=matrix) if n == k else i
                                   for n, i in enumerate(sc.instances)])
    again = build_geometry(moved, (sc, g))
    full = build_geometry(moved)
    _assert_same_geometry(again, full)
    placed, when = placements(moved)
    rewritten = _moved_only(moved, placed, when, sc, g)
    assert (rewritten is None) == (k == 3)  # only the squashed one falls back
    assert not np.array_equal(full.vertices, g.vertices)  # it did move
    if len(full.triangles) == len(g.triangles):  # rows of the others are the earlier ones
        still = g.tri_instance != k
        np.testing.assert_array_equal(again.corner_normals[still], g.corner_normals[still])
