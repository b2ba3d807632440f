"""Scene camera and render resolution -> mdlc_core.Camera."""
import numpy as np
from mdlc_core.scene import Camera

from .report import ExportError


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
