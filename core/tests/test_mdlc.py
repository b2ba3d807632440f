"""Multidimensional lightcuts: gather trees, the product-graph cut against
the exact sum over the same gather and light points (anti-aliasing, depth
of field, motion), the lens and the time machinery."""
import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.camera.model import CameraModel
from mdlc_core.gather.tree import build_gather_trees
from mdlc_core.sampling import regular_polygon
from mdlc_core.settings import CutSettings

from scenes import many_lights_scene, translate
from checks import assert_within_bound, relative_errors, render_pair
from test_lightcuts import random_points


def leaves_under(tree, node):
    if tree.left[node] < 0:
        return [int(tree.rep[0, node])]
    return leaves_under(tree, tree.left[node]) + leaves_under(tree, tree.right[node])


@pytest.mark.parametrize("glossy", [False, True])
def test_gather_tree_partitions_each_group(glossy):
    """Every group's tree holds exactly its gather points; each node's box,
    strength and representatives are those of its points."""
    points = random_points(200, glossy)
    group = np.sort(np.random.default_rng(2).integers(0, 12, 200))
    tree = build_gather_trees(points, group, 14, scale=1.0)
    for g in range(14):
        members = np.nonzero(group == g)[0]
        root = tree.roots[g]
        if len(members) == 0:
            assert root < 0
            continue
        assert sorted(leaves_under(tree, root)) == list(members)
        inner = [root]
        while inner:
            node = inner.pop()
            mine = np.array(sorted(leaves_under(tree, node)))
            assert np.allclose(tree.strength[node], points.coefficient[mine].sum(axis=0))
            assert np.allclose(tree.lo[node], points.position[mine].min(axis=0))
            assert set(tree.rep[:, node]) <= set(mine)
            if tree.left[node] >= 0:
                inner += [tree.left[node], tree.right[node]]


def test_gather_representatives_follow_strength():
    """A node keeps its children's representatives in proportion to their
    luminance: over 2,000 two-point trees x 16 sets, the brighter point
    (strength 3 to 1) represents the root 75% of the time, within 1.5%."""
    points = random_points(4000, False)
    points.coefficient[:] = np.where(np.arange(4000)[:, None, None] % 2 == 0, 1.0, 3.0)
    tree = build_gather_trees(points, np.arange(4000) // 2, 2000, scale=1.0)
    bright = tree.rep[:, tree.roots] % 2 == 1
    assert abs(bright.mean() - 0.75) < 0.015


def test_gather_tree_splits_surface_from_volume_points():
    """A tree's root separates surface points from volume points when its
    two subtrees can hold them apart: 24 points pad to 32 leaves, 16 a
    side, so 10 surface points and 14 volume points split by kind, and 4
    and 20 cannot (each child then holds both kinds or one child both)."""
    for surfaces, apart in ((10, True), (4, False)):
        points = random_points(24, False)
        points.volume = np.arange(24) >= surfaces
        points.phase_g = np.zeros(24)
        tree = build_gather_trees(points, np.zeros(24, np.int64), 1, scale=1.0)
        root = tree.roots[0]
        kinds = [set(points.volume[leaves_under(tree, c)])
                 for c in (tree.left[root], tree.right[root])]
        assert all(len(k) == 1 for k in kinds) == apart


def dof_scene(count, width, height, radius=0.15):
    sc = many_lights_scene(count, width, height)
    sc.camera.aperture_radius = radius
    sc.camera.focus_distance = 8.6  # the middle box
    sc.camera.aperture_blades = 6
    return sc


@pytest.mark.parametrize("case", ["anti-aliasing", "depth of field"])
def test_mdlc_within_twice_the_error_ratio(case):
    """The acceptance criterion on pixel area and on pixel area x lens: 99%
    of pixels within 2 x error_ratio of the exact sum of the same pairs,
    with a cut of a small share of the pairs, below max_cut in 99% of
    pixels, and the Error Bound pass bounding the error."""
    if case == "anti-aliasing":
        scene, spp = many_lights_scene(3000, 24, 18), 16
    else:
        scene, spp = dof_scene(3000, 24, 18), 32
    cuts, exact = render_pair(scene, "MDLC", spp)
    err = relative_errors(cuts, exact)
    assert len(err) > 0.9 * 24 * 18
    assert np.quantile(err, 0.99) <= 2 * 0.02
    s = cuts.stats
    assert s.cut_per_pixel / s.pairs_per_pixel < 0.03
    # Ended by the criterion, not the size limit, in 99% of pixels (with
    # depth of field 3 of 432 pixels reach max_cut; their error is bounded
    # like the others').
    assert np.mean(cuts.cut_size >= CutSettings().max_cut) <= 0.01
    assert_within_bound(cuts, exact)


def test_mdlc_cut_grows_slower_than_gather_points():
    """16x the gather points: the per-pixel cut grows less than 4x, and
    stays below the 16 lightcuts the same samples need."""
    scene = many_lights_scene(3000, 16, 12)
    one = m.render(scene, m.RenderSettings(eye_samples=1))
    many = m.render(scene, m.RenderSettings(eye_samples=16))
    lightcuts = m.render(scene, m.RenderSettings(method="LIGHTCUTS", eye_samples=16))
    assert many.stats.cut_per_pixel < 4.0 * one.stats.cut_per_pixel
    assert many.stats.cut_per_pixel < 0.7 * lightcuts.stats.cut_per_pixel


def test_lens_rays_meet_on_the_plane_of_focus():
    """Rays through one raster point and any lens point cross the plane of
    focus where the pinhole ray does; lens points fill the aperture."""
    sc = dof_scene(1, 40, 30, radius=0.2)
    sc.camera.aperture_ratio = 2.0
    cam = CameraModel(sc.camera)
    u = np.random.default_rng(0).random((500, 2))
    x, y = np.full(500, 13.3), np.full(500, 21.7)
    o, d, _ = cam.generate_rays(x, y, u)
    po, pd, _ = cam.generate_rays(x[:1], y[:1])
    depth = sc.camera.focus_distance
    hit = o + d * ((depth - cam.depth(o)) / (d @ cam.forward))[:, None]
    pinhole = po + pd * ((depth - cam.depth(po)) / (pd @ cam.forward))[:, None]
    assert np.abs(hit - pinhole).max() < 1e-9
    lens = cam.lens_points(u)
    assert np.abs(lens[:, 0]).max() <= 0.1 + 1e-12 and np.abs(lens[:, 1]).max() <= 0.2 + 1e-12
    assert np.abs(lens[:, 1]).max() > 0.17  # reaches out to the blades


def test_regular_polygon_is_uniform_and_inside():
    u = np.random.default_rng(1).random((20000, 2))
    p = regular_polygon(u, 5, 0.3)
    angles = 0.3 + 2 * np.pi * np.arange(5) / 5
    # Inside every edge's half-plane: the apothem is cos(pi / 5).
    normals = np.stack([np.cos(angles + np.pi / 5), np.sin(angles + np.pi / 5)], 1)
    assert (p @ normals.T <= np.cos(np.pi / 5) + 1e-12).all()
    # Uniform: the inner disk of radius 0.5 holds its area share.
    area = 2.5 * np.sin(2 * np.pi / 5)
    share = (np.hypot(p[:, 0], p[:, 1]) < 0.5).mean()
    assert share == pytest.approx(np.pi * 0.25 / area, abs=0.01)


def test_tiny_aperture_is_the_pinhole_image():
    """A lens a picometre wide renders the pinhole image: the lens samples
    move the rays' origins and nothing else."""
    scene = many_lights_scene(600, 12, 9)
    a = m.render(scene, m.RenderSettings(eye_samples=4))
    scene.camera.aperture_radius = 1e-12
    b = m.render(scene, m.RenderSettings(eye_samples=4))
    assert np.allclose(a.combined, b.combined, rtol=1e-5, atol=1e-7)


def moving_scene(count, width, height, instants, move_light=False, still=False):
    """many_lights_scene with the middle box sliding 1.5 m along x over the
    shutter (and, with move_light, one bright light sliding 2 m); still:
    the same motion arrays with every instant equal (nothing moves)."""
    sc = many_lights_scene(count, width, height)
    sc.time_instants = instants
    steps = np.linspace(0.0, 0.0 if still else 1.5, instants)
    box = sc.instances[2]
    box.motion = np.stack([np.asarray(box.matrix) @ translate(s, 0, 0) for s in steps])
    if move_light:
        lamp = m.Light("lamp", "POINT", np.ones(3), 300.0, translate(-1.0, -1.0, 1.5))
        lamp.motion = np.stack([translate(s * 4 / 3, 0, 0) @ lamp.matrix for s in steps])
        sc.lights.append(lamp)
    return sc


@pytest.mark.parametrize("move_light", [False, True])
def test_time_within_twice_the_error_ratio(move_light):
    """The acceptance criterion with synthetic motion (a moving box, and a
    moving light whose points exist per time instant): MDLC and Lightcuts
    against the exact sum of the same time-matched pairs."""
    scene = moving_scene(2000, 24, 18, instants=8, move_light=move_light)
    for method in ("MDLC", "LIGHTCUTS"):
        cuts, exact = render_pair(scene, method, 32)
        err = relative_errors(cuts, exact)
        assert np.quantile(err, 0.99) <= 2 * 0.02, method
        assert_within_bound(cuts, exact)


def test_moving_scene_with_vpls_within_twice_the_error_ratio():
    """A moving box lit by point lights and their VPLs: the VPLs its motion
    touches exist per instant and get one cut per pixel and instant, whose
    pairs keep an error relative to the pixel's light. Against the exact
    sum of the same time-matched pairs: 99% of pixels within 2 x
    error_ratio (measured 2.6%; a threshold 1000x looser fails), and
    the Error Bound pass bounding the error. (111 of the 1,277 VPLs are
    per instant.)"""
    from mdlc_core.settings import VPLSettings
    scene = moving_scene(300, 16, 12, instants=4)
    cuts, exact = render_pair(scene, "MDLC", 16, indirect=VPLSettings(paths=3000, bounces=1))
    assert exact.stats.vpls > 1000
    err = relative_errors(cuts, exact)
    assert np.quantile(err, 0.99) <= 2 * 0.02
    assert_within_bound(cuts, exact)


def test_motion_that_stays_put_is_the_still_image():
    """Instances and lights with a transform per instant that never changes
    render the still image (exactly, pair by pair): time costs nothing in
    the result."""
    frozen = m.render(moving_scene(300, 12, 9, instants=4, move_light=True, still=True),
                      m.RenderSettings(method="EXACT", eye_samples=8))
    lamp = many_lights_scene(300, 12, 9)
    lamp.lights.append(m.Light("lamp", "POINT", np.ones(3), 300.0, translate(-1.0, -1.0, 1.5)))
    still = m.render(lamp, m.RenderSettings(method="EXACT", eye_samples=8))
    assert np.allclose(frozen.combined, still.combined, rtol=1e-4, atol=1e-6)


def test_motion_blur_is_the_mean_over_instants():
    """A moving box: the image over the shutter is, in its total light, the
    mean of the still images at each instant (within 1%)."""
    instants = 4
    moving = m.render(moving_scene(200, 16, 12, instants), m.RenderSettings(
        method="EXACT", eye_samples=16))
    stills = []
    for t in range(instants):
        sc = moving_scene(200, 16, 12, instants)
        box = sc.instances[2]
        box.matrix, box.motion = box.motion[t], None
        sc.time_instants = 1
        stills.append(m.render(sc, m.RenderSettings(method="EXACT", eye_samples=16)).combined)
    mean = np.mean(stills, axis=0)
    assert moving.combined[..., :3].sum() == pytest.approx(mean[..., :3].sum(), rel=0.01)
    # ...and it differs from every single instant where the box passes.
    assert all(np.abs(moving.combined - s).max() > 0.05 for s in stills)


def test_deforming_mesh_renders_as_the_moving_one():
    """A box whose vertices move (one mesh per instant, Instance.mesh_motion)
    renders as the same box moved by per-instant transforms."""
    from dataclasses import replace
    instants = 4
    settings = m.RenderSettings(method="EXACT", eye_samples=16)
    moving = m.render(moving_scene(200, 16, 12, instants), settings)
    sc = moving_scene(200, 16, 12, instants)
    box = sc.instances[2]
    base = sc.meshes[box.mesh]
    ids = []
    for mat in box.motion:  # translations: the same vertices, moved
        sc.meshes.append(replace(base, positions=(base.positions + mat[:3, 3]).astype(np.float32)))
        ids.append(len(sc.meshes) - 1)
    box.motion, box.mesh_motion = None, np.array(ids)
    deforming = m.render(sc, settings)
    assert np.allclose(deforming.combined, moving.combined, rtol=1e-4, atol=1e-5)
    # ...and not the still box.
    box.mesh_motion = None
    assert np.abs(m.render(sc, settings).combined - moving.combined).max() > 0.05


@pytest.mark.parametrize("method, size", [("MDLC", (64, 48)), ("MDLC", (320, 180)),
                                          ("EXACT", (64, 48))])
def test_bands_cover_the_image_and_keep_every_core_busy(method, size):
    """Bands are contiguous runs covering every pixel once, at least 8 per
    core, at most max_band_pixels; the exact sum's bands also keep to the
    pair budget."""
    from mdlc_core import parallel
    settings = m.RenderSettings(method=method, eye_samples=16, exact_below=0)
    r = m.Renderer(many_lights_scene(1000, *size), settings)
    pixels = size[0] * size[1]
    bands = r._bands(pixels)
    assert bands[0][0] == 0 and bands[-1][1] == pixels
    assert all(a1 == b0 for (_, a1), (b0, _) in zip(bands[:-1], bands[1:]))
    width = np.array([b - a for a, b in bands])
    assert len(bands) >= 8 * parallel.THREADS
    assert width.max() <= settings.max_band_pixels
    if method == "EXACT":
        assert width.max() * 16 * len(r.lights) <= settings.pairs_per_band


def test_zoom_blur_is_the_mean_over_focal_lengths():
    """A camera zooming from 35 to 70 mm over the shutter (Camera.lens_motion)
    renders the mean of the still images at each instant's focal length:
    per pixel within eye-sample noise, where the still image at the middle
    focal length is far off."""
    instants, lenses = 4, np.array([35.0, 45.0, 57.0, 70.0])
    settings = m.RenderSettings(method="EXACT", eye_samples=64)
    sc = many_lights_scene(200, 16, 12)
    sc.camera.lens_motion, sc.time_instants = lenses, instants
    zoom = m.render(sc, settings).combined[..., :3]
    stills = []
    for f in lenses:
        sc = many_lights_scene(200, 16, 12)
        sc.camera.lens = f
        stills.append(m.render(sc, settings).combined[..., :3])
    mean = np.mean(stills, axis=0)
    err = np.abs(zoom - mean).mean() / mean.mean()
    off = np.abs(stills[1] - mean).mean() / mean.mean()
    assert err < 0.05 and off > 4 * err, (err, off)
