"""Scene camera and render resolution -> mdlc_core.Camera."""
from dataclasses import replace

import numpy as np
from mdlc_core.scene import Camera

from .report import ExportError, Report


def render_size(scene) -> tuple[int, int]:
    """Full frame size in pixels after the resolution percentage, as Blender
    computes it."""
    r = scene.render
    return (max(1, int(r.resolution_x * r.resolution_percentage / 100)),
            max(1, int(r.resolution_y * r.resolution_percentage / 100)))


def border_region(scene, width: int, height: int) -> tuple[int, int, int, int]:
    """Raster region (x0, y0, x1, y1) Blender renders: the border, truncated
    to pixels the way the render pipeline does, or the whole frame."""
    r = scene.render
    if not r.use_border:
        return 0, 0, width, height
    f = np.float32
    x0, x1 = int(f(r.border_min_x) * f(width)), int(f(r.border_max_x) * f(width))
    y0, y1 = int(f(r.border_min_y) * f(height)), int(f(r.border_max_y) * f(height))
    if x1 <= x0 or y1 <= y0:
        return 0, 0, width, height
    return x0, y0, x1, y1


def export_camera(scene, camera_object, width: int, height: int) -> Camera:
    if camera_object is None:
        raise ExportError("The scene has no active camera: add a camera and make it "
                          "active (Scene properties > Camera)")
    if camera_object.type != "CAMERA":
        raise ExportError(f"The active camera '{camera_object.name}' is a "
                          f"{camera_object.type.lower()}, not a camera")
    cam = camera_object.data
    if cam.type == "PANO":
        raise ExportError(f"Camera '{camera_object.name}': panoramic cameras are not "
                          "supported by MDLC; use Perspective or Orthographic")
    r = scene.render
    return Camera(
        matrix=np.array(camera_object.matrix_world, np.float64),
        width=width, height=height, kind=cam.type, lens=cam.lens,
        sensor_width=cam.sensor_width, sensor_height=cam.sensor_height,
        sensor_fit=cam.sensor_fit, ortho_scale=cam.ortho_scale,
        shift_x=cam.shift_x, shift_y=cam.shift_y,
        pixel_aspect_x=r.pixel_aspect_x, pixel_aspect_y=r.pixel_aspect_y,
        clip_start=cam.clip_start, clip_end=cam.clip_end)


def export_depth_of_field(camera: Camera, camera_object, depsgraph, report) -> None:
    """Blender's depth of field onto `camera` as Cycles reads it: aperture
    radius = focal length / (2 f-stop) (m), focus distance along the view
    axis to the focus object's origin or the set distance, blades, rotation
    and ratio. Orthographic depth of field is not rendered (a warning)."""
    dof = camera_object.data.dof
    if not dof.use_dof:
        return
    if camera.kind != "PERSP":
        report.warn(f"Camera '{camera_object.name}': depth of field of orthographic cameras "
                    "is not rendered by MDLC")
        return
    m = camera.matrix
    distance = dof.focus_distance
    if dof.focus_object is not None:
        target = dof.focus_object.evaluated_get(depsgraph).matrix_world.translation
        view = -m[:3, 2] / max(np.linalg.norm(m[:3, 2]), 1e-30)
        distance = abs(float(np.dot(view, np.array(target) - m[:3, 3])))
    lens = camera_object.data.lens  # mm; a camera view's zoom is not the lens's
    camera.aperture_radius = lens * 1e-3 / (2.0 * max(dof.aperture_fstop, 1e-5))
    camera.focus_distance = max(distance, 1e-5)
    camera.aperture_blades = dof.aperture_blades if dof.aperture_blades >= 3 else 0
    camera.aperture_rotation = dof.aperture_rotation
    camera.aperture_ratio = dof.aperture_ratio


def view_camera(window_matrix, view_matrix, width: int, height: int) -> Camera:
    """The Camera of a 3D view region (`region_data.window_matrix` and
    `view_matrix`, OpenGL conventions, rows as in mathutils) of width x
    height pixels: perspective or orthographic as the projection is, with
    its clip range, off-centre shift and, in camera view, the zoom and
    offset of the camera frame inside the region; no depth of field
    (camera_view_depth_of_field adds the scene camera's in camera view)."""
    p = np.array(window_matrix, np.float64)
    aspect = width / height
    ortho = abs(p[3, 3] - 1.0) < 1e-9 and abs(p[3, 2]) < 1e-9
    if ortho:
        near, far = (p[2, 3] + 1.0) / p[2, 2], (p[2, 3] - 1.0) / p[2, 2]
        kind = dict(kind="ORTHO", ortho_scale=2.0 / p[0, 0], shift_x=-p[0, 3] / 2.0,
                    shift_y=-p[1, 3] / (2.0 * aspect))
    else:
        near, far = p[2, 3] / (p[2, 2] - 1.0), p[2, 3] / (p[2, 2] + 1.0)
        kind = dict(kind="PERSP", lens=18.0 * p[0, 0], shift_x=p[0, 2] / 2.0,
                    shift_y=p[1, 2] / (2.0 * aspect))
    return Camera(matrix=np.linalg.inv(np.array(view_matrix, np.float64)), width=width,
                  height=height, sensor_width=36.0, sensor_fit="HORIZONTAL",
                  clip_start=float(near), clip_end=float(far), **kind)


def camera_view_depth_of_field(camera: Camera, depsgraph) -> Camera:
    """A 3D view's camera (view_camera) looking through the scene camera
    with that camera's depth of field, as Cycles' viewport renders it in
    camera view (its warnings are the final render's to give)."""
    obj = depsgraph.scene.camera
    if obj is None or obj.type != "CAMERA":
        return camera
    camera = replace(camera)
    export_depth_of_field(camera, obj.evaluated_get(depsgraph), depsgraph, Report())
    return camera
