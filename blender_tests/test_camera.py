"""Our camera projection against Blender's own camera matrix
(Object.calc_matrix_camera), for perspective and orthographic cameras, every
sensor fit, shifts and pixel aspects: projected vertices agree to 0.01 px."""
import numpy as np
import pytest

import bpy

from addon.export.camera import export_camera, render_size
from mdlc_core.camera.model import CameraModel

CASES = [
    # (type, sensor_fit, resolution, pixel aspect, shift)
    ("PERSP", "AUTO", (160, 90), (1, 1), (0, 0)),
    ("PERSP", "AUTO", (90, 160), (1, 1), (0.1, -0.2)),
    ("PERSP", "HORIZONTAL", (120, 100), (1, 1), (0.3, 0.05)),
    ("PERSP", "VERTICAL", (160, 90), (1, 1), (-0.2, 0.1)),
    ("PERSP", "VERTICAL", (90, 160), (2, 1), (0.05, 0.15)),
    ("PERSP", "AUTO", (160, 90), (1, 1.5), (0.0, 0.0)),
    ("ORTHO", "AUTO", (160, 90), (1, 1), (0.2, 0.1)),
    ("ORTHO", "HORIZONTAL", (90, 160), (1, 1), (0, 0)),
    ("ORTHO", "VERTICAL", (160, 90), (1.5, 1), (-0.1, 0.3)),
]


def blender_projection(scene, cam_ob, points):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    w, h = render_size(scene)
    r = scene.render
    proj = cam_ob.calc_matrix_camera(depsgraph, x=w, y=h, scale_x=r.pixel_aspect_x,
                                     scale_y=r.pixel_aspect_y)
    view = cam_ob.matrix_world.normalized().inverted()
    m = np.array(proj @ view)
    hp = np.c_[points, np.ones(len(points))] @ m.T
    ndc = hp[:, :2] / hp[:, 3:4]
    return np.stack([(ndc[:, 0] + 1) * 0.5 * w, (ndc[:, 1] + 1) * 0.5 * h], axis=1)


@pytest.mark.parametrize("kind, fit, res, aspect, shift", CASES)
def test_projection_matches_blender(scene, kind, fit, res, aspect, shift):
    scene.render.resolution_x, scene.render.resolution_y = res
    scene.render.pixel_aspect_x, scene.render.pixel_aspect_y = aspect
    cam_ob = scene.camera
    cam = cam_ob.data
    cam.type, cam.sensor_fit = kind, fit
    cam.sensor_width, cam.sensor_height = 36.0, 20.0
    cam.lens, cam.ortho_scale = 42.0, 7.5
    cam.shift_x, cam.shift_y = shift
    cam_ob.scale = (1.3, 0.7, 2.0)  # scale must not change the projection
    bpy.context.view_layer.update()
    cube = bpy.data.objects["Cube"]
    pts = np.array([cube.matrix_world @ v.co for v in cube.data.vertices])
    pts = np.vstack([pts, np.random.default_rng(1).uniform(-3, 3, (50, 3))])
    w, h = render_size(scene)
    ours = CameraModel(export_camera(scene, cam_ob, w, h)).project(pts)
    ref = blender_projection(scene, cam_ob, pts)
    err = np.abs(ours - ref).max()
    print(f"{kind} {fit} {res} aspect {aspect} shift {shift}: max {err:.2e} px")
    assert err < 0.01, f"max projection difference {err:.4f} px"


def test_rays_pass_through_projected_points(scene):
    """generate_rays and project are inverse: a ray through raster (x, y)
    projects back to (x, y)."""
    w, h = render_size(scene)
    model = CameraModel(export_camera(scene, scene.camera, w, h))
    x = np.array([0.5, 10.25, w - 0.5])
    y = np.array([0.5, 20.75, h - 0.5])
    o, d, _ = model.generate_rays(x, y)
    back = model.project(o + 5.0 * d)
    assert np.abs(back - np.c_[x, y]).max() < 1e-6


def test_depth_of_field_export(scene):
    """Depth of field as Cycles reads it: aperture radius = focal length /
    (2 f-stop), focus distance along the view axis to the focus object,
    blades, rotation and ratio; none without use_dof."""
    from addon.export.objects import export_scene
    cam = scene.camera
    dof = cam.data.dof
    depsgraph = bpy.context.evaluated_depsgraph_get()
    assert export_scene(depsgraph)[0].camera.aperture_radius == 0.0
    cam.data.lens = 50.0
    dof.use_dof = True
    dof.aperture_fstop = 2.0
    dof.aperture_blades = 6
    dof.aperture_rotation = 0.3
    dof.aperture_ratio = 1.5
    dof.focus_object = bpy.data.objects["Cube"]
    depsgraph = bpy.context.evaluated_depsgraph_get()
    c = export_scene(depsgraph)[0].camera
    assert c.aperture_radius == pytest.approx(0.05 / 4.0)
    m = np.array(cam.matrix_world)
    view = -m[:3, 2] / np.linalg.norm(m[:3, 2])
    target = np.array(bpy.data.objects["Cube"].matrix_world.translation)
    assert c.focus_distance == pytest.approx(abs(view @ (target - m[:3, 3])))
    assert (c.aperture_blades, c.aperture_ratio) == (6, 1.5)
    assert c.aperture_rotation == pytest.approx(0.3)
    dof.focus_object = None
    dof.focus_distance = 3.5
    depsgraph = bpy.context.evaluated_depsgraph_get()
    assert export_scene(depsgraph)[0].camera.focus_distance == pytest.approx(3.5)
