"""Drawing a viewport image with Blender's gpu module: the image becomes
a half-float texture drawn over the 3D view's region through the
display-space shader (the scene's view transform and look)."""
import gpu
import numpy as np
from gpu_extras.presets import draw_texture_2d

HALF_MAX = 65000.0  # values are clamped under half-float overflow (65504)


def _buffer(pixels: np.ndarray):
    """A gpu Buffer holding the pixels (h, w, 4) float32: shared with the
    array where the gpu module takes the buffer protocol, else copied."""
    try:
        return gpu.types.Buffer("FLOAT", pixels.shape, pixels)
    except (TypeError, ValueError):
        return gpu.types.Buffer("FLOAT", pixels.size, pixels.ravel().tolist())


class Display:
    """The texture of the last image uploaded (re-uploaded only when a new
    image arrives)."""

    def __init__(self):
        self.texture = None
        self.source = None

    def upload(self, pixels: np.ndarray):
        if pixels is self.source:
            return
        self.source = pixels
        finite = np.nan_to_num(pixels, nan=0.0, posinf=HALF_MAX, neginf=0.0)
        data = np.ascontiguousarray(np.clip(finite, 0.0, HALF_MAX), np.float32)
        h, w = data.shape[:2]
        self.texture = gpu.types.GPUTexture((w, h), format="RGBA16F", data=_buffer(data))

    def draw(self, engine, scene, width: int, height: int):
        """Draw the texture stretched over a width x height region."""
        if self.texture is None:
            return
        gpu.state.blend_set("ALPHA_PREMULT")
        engine.bind_display_space_shader(scene)
        draw_texture_2d(self.texture, (0, 0), width, height)
        engine.unbind_display_space_shader()
        gpu.state.blend_set("NONE")
