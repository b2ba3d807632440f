"""Image texture lookup with Blender's conventions: UV (0, 0) is the
bottom-left corner of the image, rows are stored bottom-up, extension is
REPEAT, interpolation 'Linear' (bilinear between pixel centres) or 'Closest'."""
from __future__ import annotations

import numpy as np

from ..scene import Texture


def sample(tex: Texture, uv: np.ndarray) -> np.ndarray:
    """Texture colour (N, 3) float32 at uv (N, 2)."""
    h, w = tex.pixels.shape[:2]
    x = uv[:, 0] * w
    y = uv[:, 1] * h
    if tex.interpolation == "Closest":
        xi = np.floor(x).astype(np.int64) % w
        yi = np.floor(y).astype(np.int64) % h
        return tex.pixels[yi, xi]
    x = x - 0.5
    y = y - 0.5
    x0 = np.floor(x)
    y0 = np.floor(y)
    fx = (x - x0)[:, None]
    fy = (y - y0)[:, None]
    x0 = x0.astype(np.int64) % w
    y0 = y0.astype(np.int64) % h
    x1 = (x0 + 1) % w
    y1 = (y0 + 1) % h
    p = tex.pixels
    row0 = p[y0, x0] * (1 - fx) + p[y0, x1] * fx
    row1 = p[y1, x0] * (1 - fx) + p[y1, x1] * fx
    return (row0 * (1 - fy) + row1 * fy).astype(np.float32)


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """sRGB-encoded values in [0, 1] to scene-linear."""
    c = np.asarray(c, np.float32)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4).astype(np.float32)
