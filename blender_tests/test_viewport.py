"""The rendered viewport without a window: the 3D view's camera, the
update logic (scripted depsgraph updates: what each edit re-exports and
which prepared stages it rebuilds), and the worker session (progressive
passes, cancelling stale work, the time limit)."""
import time
from dataclasses import replace

import bpy
import mdlc_core
import numpy as np
import pytest
from mathutils import Vector

import harness
from addon.engine import preview_settings
from addon.export.camera import (camera_view_depth_of_field, export_camera,
                                 export_depth_of_field, view_camera)
from addon.export.report import Report
from addon.export.sync import SceneSync
from addon.viewport import ViewportSession, coarse_divisor
from mdlc_core.camera.model import CameraModel

W, H = 64, 36


def _region_camera(scene, w=W, h=H):
    """The Camera a 3D view in camera view would export (projection and
    view matrices as Blender computes them for the scene camera)."""
    ob = scene.camera
    depsgraph = bpy.context.evaluated_depsgraph_get()
    window = ob.calc_matrix_camera(depsgraph, x=w, y=h)
    return view_camera(window, ob.matrix_world.inverted(), w, h)


@pytest.mark.parametrize("kind", ["PERSP", "ORTHO"])
def test_view_camera_casts_the_rays_of_the_scene_camera(kind):
    scene = harness.factory_scene((W, H))
    cam = scene.camera.data
    cam.type, cam.shift_x, cam.shift_y, cam.lens, cam.ortho_scale = kind, 0.1, -0.05, 35.0, 5.0
    cam.clip_start, cam.clip_end = 0.3, 60.0
    expected = CameraModel(export_camera(scene, scene.camera, W, H))
    got = CameraModel(_region_camera(scene))
    x, y = np.meshgrid(np.linspace(0, W, 7), np.linspace(0, H, 5))
    for a, b in zip(got.generate_rays(x.ravel(), y.ravel()),
                    expected.generate_rays(x.ravel(), y.ravel())):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-5)


def test_camera_view_renders_the_scene_camera_depth_of_field():
    """In camera view the viewport's camera has the scene camera's lens:
    the same rays through the same lens samples as the final render's,
    though the region is zoomed (its projection's focal length is not the
    lens's)."""
    scene = harness.factory_scene((W, H))
    dof = scene.camera.data.dof
    dof.use_dof, dof.focus_distance, dof.aperture_fstop, dof.aperture_blades = True, 4.0, 0.8, 5
    depsgraph = bpy.context.evaluated_depsgraph_get()
    expected = export_camera(scene, scene.camera, W, H)
    export_depth_of_field(expected, scene.camera, depsgraph, Report())
    ob = scene.camera
    window = ob.calc_matrix_camera(depsgraph, x=W, y=H)
    window[0][0] *= 2.0  # the camera frame zoomed in the region
    window[1][1] *= 2.0
    zoomed = view_camera(window, ob.matrix_world.inverted(), W, H)
    assert zoomed.lens == pytest.approx(2 * ob.data.lens)
    got = camera_view_depth_of_field(zoomed, depsgraph)
    assert not zoomed.has_lens and got.has_lens
    for field in ("aperture_radius", "focus_distance", "aperture_blades"):
        assert getattr(got, field) == pytest.approx(getattr(expected, field)), field
    got = camera_view_depth_of_field(_region_camera(scene), depsgraph)
    x, y = np.meshgrid(np.linspace(0, W, 7), np.linspace(0, H, 5))
    lens = np.random.default_rng(0).random((x.size, 2))
    for a, b in zip(CameraModel(got).generate_rays(x.ravel(), y.ravel(), lens),
                    CameraModel(expected).generate_rays(x.ravel(), y.ravel(), lens)):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-5)


class _Updates:
    """Re-exports through a SceneSync from the depsgraph_update_post
    handler, as view_update does with depsgraph.updates."""

    def __init__(self, scene):
        self.sync = SceneSync()
        self.camera = _region_camera(scene)
        self.core, _, _, self.stale = self.sync.export(
            bpy.context.evaluated_depsgraph_get(), None, self.camera)
        self.renderer = mdlc_core.Renderer(self.core, SETTINGS)
        bpy.app.handlers.depsgraph_update_post.append(self)

    def __call__(self, scene, depsgraph):
        self.core, _, _, self.stale = self.sync.export(depsgraph, depsgraph.updates,
                                                       self.camera)

    def edit(self, change):
        """Apply change(), let the depsgraph evaluate; returns (meshes that
        changed, materials converted, world converted, prepared stages
        rebuilt, mesh BVHs built). Meshes read again but unchanged do not count:
        Blender 5.3 reports a material edit as a geometry update too."""
        change()
        bpy.context.view_layer.update()
        stats = self.sync.stats
        renderer = mdlc_core.Renderer(self.core, SETTINGS, previous=self.renderer,
                                      changed=self.stale)
        bvhs = renderer.tracer.bvhs
        built = 0 if renderer.tracer is self.renderer.tracer else len(bvhs.by_mesh) - bvhs.reused
        self.renderer = renderer
        assert stats["meshes"] >= stats["meshes_changed"]
        return (stats["meshes_changed"], stats["materials"], stats["world"],
                renderer.prepared.rebuilt, built)

    def close(self):
        bpy.app.handlers.depsgraph_update_post.remove(self)


SETTINGS = mdlc_core.RenderSettings(eye_samples=1)


@pytest.fixture
def updates():
    scene = harness.factory_scene((W, H))
    harness.add_floor(0.5)
    bpy.ops.mesh.primitive_uv_sphere_add(location=(2.5, 0, 0))
    u = _Updates(scene)
    yield u
    u.close()


def test_each_edit_re_exports_and_rebuilds_only_what_it_changed(updates):
    cube, light = bpy.data.objects["Cube"], bpy.data.objects["Light"]
    material = bpy.data.materials["Material"]
    assert updates.sync.stats["meshes"] == 3 and updates.stale == {"geometry", "materials",
                                                                    "lights"}

    def move():
        cube.location.x += 0.5

    def recolour():
        material.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (
            0.9, 0.1, 0.1, 1.0)

    def brighten():
        light.data.energy *= 2.0

    def hide():
        cube.hide_set(True)

    def show():
        cube.hide_set(False)

    def reshape():
        cube.data.vertices[0].co += Vector((0.0, 0.0, 0.3))
        cube.data.update()

    def touch():  # a geometry update that changes nothing
        cube.data.update()

    def world():
        background = bpy.context.scene.world.node_tree.nodes["Background"]
        background.inputs["Color"].default_value = (0.05, 0.05, 0.05, 1.0)
        background.inputs["Strength"].default_value = 1.0

    # (edit, meshes and materials converted, world, prepared stages rebuilt,
    # mesh BVHs built: a move places the kept mesh BVHs anew, an unhidden
    # or reshaped mesh gets its BVH again)
    cases = [
        (move, 0, 0, False, {"geometry", "lights"}, 0),
        (recolour, 0, 1, False, {"materials", "lights"}, 0),
        (brighten, 0, 0, False, {"lights"}, 0),
        (hide, 0, 0, False, {"geometry", "lights"}, 0),
        (show, 0, 0, False, {"geometry", "lights"}, 1),
        (touch, 0, 0, False, set(), 0),
        (reshape, 1, 0, False, {"geometry", "lights"}, 1),
        (world, 0, 0, True, {"lights"}, 0),
    ]
    for change, meshes, materials, world_, rebuilt, bvhs in cases:
        got = updates.edit(change)
        assert got == (meshes, materials, world_, rebuilt, bvhs), change.__name__
    names = {i.name for i in updates.core.instances}
    assert "Cube" in names and len(updates.core.instances) == 3


def test_a_re_export_renders_what_a_fresh_export_renders(updates):
    cube = bpy.data.objects["Cube"]
    updates.edit(lambda: setattr(cube, "location", (0.4, 0.3, 0.2)))
    updates.edit(lambda: setattr(bpy.data.lights["Light"], "energy", 700.0))
    fresh, _, _, _ = SceneSync().export(bpy.context.evaluated_depsgraph_get(), None,
                                        updates.camera)
    np.testing.assert_array_equal(updates.renderer.render().combined,
                                  mdlc_core.Renderer(fresh, SETTINGS).render().combined)


def _core_scene(w=W, h=H):
    scene = harness.factory_scene((w, h))
    harness.add_floor(0.5)
    core, _, _, _ = SceneSync().export(bpy.context.evaluated_depsgraph_get(), None,
                                       _region_camera(scene, w, h))
    return core, preview_settings(scene)


def test_session_shows_a_coarse_pass_then_the_refined_image():
    core, settings = _core_scene()
    session = ViewportSession()
    try:
        seen = []
        gen = session.submit(core, {"geometry", "materials", "lights"}, settings)
        while (frame := session.wait(gen, done=False)) is not None and not frame.done:
            if not seen or seen[-1] is not frame:
                seen.append(frame)
            time.sleep(0.01)
        assert frame is not None and frame.done and session.error is None
        d = coarse_divisor(W, H)
        assert seen[0].pixels.shape[:2] == (H // d, W // d)
        assert frame.pixels.shape == (H, W, 4)
        expected = mdlc_core.Renderer(core, settings).render().combined
        np.testing.assert_array_equal(frame.pixels, expected)
        assert not session.busy
    finally:
        session.stop()
    assert session.join(10.0)


def test_a_new_submit_cancels_the_stale_job_and_the_time_limit_keeps_the_image():
    core, settings = _core_scene(160, 90)
    session = ViewportSession()
    try:
        first = session.submit(core, {"geometry", "materials", "lights"}, settings)
        assert session.wait(first, done=False) is not None
        moved = core.camera.matrix.copy()
        moved[:3, 3] += (0.3, 0.0, 0.0)
        second = session.submit(replace(core, camera=replace(core.camera, matrix=moved)), (),
                                settings)
        frame = session.wait(second)
        assert frame.generation == second and frame.done
        assert session.renderer.prepared.rebuilt == set()  # the camera moved, nothing else
        # A stale job's frames never replace the new job's.
        assert session.frame.generation == second
        limited = session.submit(core, (), settings, time_limit=1e-3)
        frame = session.wait(limited)
        assert frame.done and frame.status == "time limit reached"
        d = coarse_divisor(160, 90)
        assert frame.pixels.shape[:2] == (90 // d, 160 // d)
    finally:
        session.stop()
    assert session.join(10.0)


def test_denoise_viewport_denoises_the_refined_image():
    from addon import denoise
    core, settings = _core_scene()
    session = ViewportSession()
    try:
        frame = session.wait(session.submit(core, {"geometry", "materials", "lights"},
                                            settings, use_denoising=True))
        assert frame is not None and frame.done
        out = mdlc_core.Renderer(core, settings).render()
        clean = denoise.denoise(out.combined, out.diffuse_color, out.normal)
        assert np.abs(clean - out.combined).max() > 1e-3  # the denoiser changed it
        np.testing.assert_array_equal(frame.pixels, clean)
    finally:
        session.stop()
