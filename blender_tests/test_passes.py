"""Pass contents, render border, resolution percentage and animation."""
import glob
import os

import numpy as np
import pytest

import bpy
import harness
from addon.passes import pass_name
from mdlc_core.scene import LUMINANCE


def top_down_plane(scene, color=(0.2, 0.5, 0.7)):
    """An orthographic camera 10 m above a large diffuse plane at z = 0."""
    bpy.data.objects.remove(bpy.data.objects["Cube"])
    bpy.ops.mesh.primitive_plane_add(size=8)
    plane = bpy.context.object
    # Lambertian: closed forms hold.
    plane.data.materials.append(harness.diffuse_material("Plane", color))
    cam = scene.camera
    cam.location, cam.rotation_euler = (0, 0, 10), (0, 0, 0)
    cam.data.type, cam.data.ortho_scale = "ORTHO", 12.0
    light = bpy.data.objects["Light"]
    light.location = (0, 0, 3)
    vl = scene.view_layers[0]
    vl.use_pass_z = vl.use_pass_normal = vl.use_pass_diffuse_color = True
    return plane


def test_data_passes(scene):
    top_down_plane(scene)
    p = harness.render_mdlc(scene, eye_samples=4)
    assert set(p) >= {"Combined", "Depth", "Normal", pass_name("DiffCol")}
    h, w = 54, 96
    for name, arr in p.items():
        assert arr.shape[:2] == (h, w), name
        assert np.isfinite(arr).all(), name
    # The plane covers the middle: 8 m of a 12 m wide view.
    mid = (slice(h // 2 - 5, h // 2 + 5), slice(w // 2 - 5, w // 2 + 5))
    assert np.allclose(p["Depth"][mid], 10.0, atol=1e-4)
    assert np.allclose(p["Normal"][mid], [0, 0, 1], atol=1e-5)
    assert np.allclose(p[pass_name("DiffCol")][mid], [0.2, 0.5, 0.7], atol=1e-5)
    assert p["Depth"][0, 0, 0] == 1e10  # background
    assert np.allclose(p["Normal"][0, 0], 0) and np.allclose(p[pass_name("DiffCol")][0, 0], 0)
    assert np.allclose(p["Combined"][..., 3], 1.0)
    # Directly below the light (3 m, 1000 W): a/pi * 1000 / (4 pi 9) x albedo.
    centre = p["Combined"][h // 2 - 1:h // 2 + 1, w // 2 - 1:w // 2 + 1, :3].mean(axis=(0, 1))
    expect = np.array([0.2, 0.5, 0.7]) / np.pi * 1000 / (4 * np.pi * (9 + 0.1 ** 2))
    assert np.allclose(centre, expect, rtol=0.01)


def test_transparent_film_alpha_is_coverage(scene):
    top_down_plane(scene)
    scene.render.film_transparent = True
    a = harness.render_mdlc(scene, eye_samples=16)["Combined"][..., 3]
    assert a[27, 48] == 1.0 and a[0, 0] == 0.0
    edge = a[27, :]
    assert ((edge > 0) & (edge < 1)).any()  # antialiased silhouette


@pytest.mark.parametrize("edge_samples", [0, 128])
def test_border_renders_the_same_pixels(scene, edge_samples):
    """A border renders its pixels as the full frame does. With the edge
    pass, the border's outermost pixels may differ: their neighbourhood,
    which decides whether they are edges, is cut off."""
    full = harness.render_mdlc(scene, eye_samples=4, edge_samples=edge_samples)["Combined"]
    r = scene.render
    r.use_border, r.use_crop_to_border = True, True
    r.border_min_x, r.border_max_x, r.border_min_y, r.border_max_y = 0.25, 0.75, 0.2, 0.6
    part = harness.render_mdlc(scene, eye_samples=4, edge_samples=edge_samples)["Combined"]
    x0, x1, y0, y1 = int(0.25 * 96), int(0.75 * 96), int(0.2 * 54), int(0.6 * 54)
    assert part.shape[:2] == (y1 - y0, x1 - x0)
    ring = 1 if edge_samples else 0
    inner = (slice(ring, part.shape[0] - ring), slice(ring, part.shape[1] - ring))
    assert np.allclose(part[inner], full[y0:y1, x0:x1][inner], atol=1e-5)


def test_resolution_percentage(scene):
    scene.render.resolution_percentage = 50
    p = harness.render_mdlc(scene, eye_samples=2)["Combined"]
    assert p.shape[:2] == (27, 48)


def test_animation_renders_every_frame(scene, tmp_path):
    cube = bpy.data.objects["Cube"]
    cube.location = (0, 0, 0)
    cube.keyframe_insert("location", frame=1)
    cube.location = (2, 0, 0)
    cube.keyframe_insert("location", frame=2)
    scene.frame_start, scene.frame_end = 1, 2
    scene.render.engine = "MDLC"
    scene.mdlc.eye_samples = 2
    scene.render.image_settings.media_type = "MULTI_LAYER_IMAGE"
    scene.render.filepath = str(tmp_path / "frame_####")
    bpy.ops.render.render(animation=True)
    files = sorted(glob.glob(str(tmp_path / "frame_*.exr")))
    assert [os.path.basename(f) for f in files] == ["frame_0001.exr", "frame_0002.exr"]
    a, b = (harness.read_exr(f)["Combined"] for f in files)
    assert np.abs(a - b).max() > 0.05  # the cube moved


@pytest.mark.parametrize("method, per_pixel", [("LIGHTCUTS", 4), ("MDLC", 1)])
def test_cut_passes_bound_the_error(scene, method, per_pixel):
    """Gather Points, Cut Size, Shadow Rays and Error Bound passes: 4 gather
    points per pixel on the plane, cuts within [1, max_cut] per cut and
    at max_cut where the scene needs more (one
    per gather point for Lightcuts, one per pixel for MDLC), at most one
    shadow ray per cut pair, and the image differs from the exact sum by no
    more than the Error Bound pass says, in every pixel."""
    top_down_plane(scene)
    bpy.ops.object.light_add(type="AREA", location=(1, 1, 2))
    bpy.context.object.data.energy = 300
    bpy.context.object.data.size = 3
    vl = scene.view_layers[0]
    vl.mdlc.use_pass_cut_size = vl.mdlc.use_pass_error_bound = True
    vl.mdlc.use_pass_gather_points = vl.mdlc.use_pass_shadow_rays = True
    # 600 area points: above the light count under which the cuts sum exactly.
    # (No edge pass: every pixel keeps its 4 gather points.)
    cuts = harness.render_mdlc(scene, eye_samples=4, method=method, max_cut=40,
                               area_light_samples=600, edge_samples=0)
    exact = harness.render_mdlc(scene, eye_samples=4, method="EXACT", area_light_samples=600,
                                edge_samples=0)
    h, w = 54, 96
    mid = (slice(h // 2 - 5, h // 2 + 5), slice(w // 2 - 5, w // 2 + 5))
    assert np.allclose(cuts["Gather Points"][mid], 4) and cuts["Gather Points"][0, 0] == 0
    cut = cuts["Cut Size"][..., 0]
    # The area light needs more than 40 pairs per cut: cuts stop at exactly 40.
    assert (cut[mid] >= 1).all() and cut.max() == 40 * per_pixel and cut[0, 0] == 0
    rays = cuts["Shadow Rays"][..., 0]
    assert (rays <= cut).all() and rays[mid].mean() > 0.5 * cut[mid].mean()
    assert np.allclose(exact["Cut Size"][mid], 4 * (16 + 600))  # every pair: sphere + area
    a = cuts["Combined"][..., :3] @ LUMINANCE
    b = exact["Combined"][..., :3] @ LUMINANCE
    bound = cuts["Error Bound"][..., 0]
    assert np.isfinite(bound).all() and (bound >= 0).all()
    assert (np.abs(a - b) <= bound * np.maximum(a, scene.mdlc.error_floor) * (1 + 1e-5)
            + 1e-7).all()
    assert 0 < np.abs(a - b)[mid].mean()  # the cut did approximate something
