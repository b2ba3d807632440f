"""Compiled texture node functions with Blender's conventions (Cycles'
intern/cycles/kernel/svm/image.h, checker.h, gradient.h, magic.h).

Images are packed RGBA float32 (pixels (sum of H W 4,)), rows bottom-up,
UV (0, 0) at the bottom-left corner; pixel (i, j) is centred at
((i + 0.5) / W, (j + 0.5) / H).
"""
from __future__ import annotations

import math

from ..jit import inline, jit
from . import opcodes as op


@inline
def _wrap_index(i, n, ext):
    """Texel index i along an axis of n texels for extension ext; -1 for
    a texel outside a CLIP image."""
    if ext == op.EXT_REPEAT:
        i = i % n
        return i + n if i < 0 else i
    if ext == op.EXT_EXTEND:
        return min(max(i, 0), n - 1)
    if ext == op.EXT_CLIP:
        return i if 0 <= i < n else -1
    # MIRROR: period 2n, the second half reversed
    m = i % (2 * n)
    if m < 0:
        m += 2 * n
    return m if m < n else 2 * n - 1 - m


@inline
def _texel(pix, off, w, h, x, y, ext, c):
    ix = _wrap_index(x, w, ext)
    iy = _wrap_index(y, h, ext)
    if ix < 0 or iy < 0:
        return 0.0
    return pix[off + (iy * w + ix) * 4 + c]


@inline
def _bspline(t):
    """Cubic B-spline weights at fraction t (Cycles' cubic interpolation)."""
    u = 1.0 - t
    w0 = u * u * u / 6.0
    w1 = (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0
    w3 = t * t * t / 6.0
    return w0, w1, 1.0 - w0 - w1 - w3, w3


@jit
def sample_image(pix, off, w, h, u, v, interp, ext, c):
    """Channel c of an image at (u, v)."""
    if ext == op.EXT_CLIP and (u < 0.0 or u > 1.0 or v < 0.0 or v > 1.0):
        return 0.0
    x = u * w
    y = v * h
    if interp == op.INTERP_CLOSEST:
        return _texel(pix, off, w, h, int(math.floor(x)), int(math.floor(y)), ext, c)
    x -= 0.5
    y -= 0.5
    fx0 = math.floor(x)
    fy0 = math.floor(y)
    tx, ty = x - fx0, y - fy0
    x0, y0 = int(fx0), int(fy0)
    if interp == op.INTERP_CUBIC:
        ax = _bspline(tx)
        ay = _bspline(ty)
        s = 0.0
        for j in range(4):
            row = 0.0
            for i in range(4):
                row += ax[i] * _texel(pix, off, w, h, x0 - 1 + i, y0 - 1 + j, ext, c)
            s += ay[j] * row
        return s
    return ((1.0 - ty) * ((1.0 - tx) * _texel(pix, off, w, h, x0, y0, ext, c)
                          + tx * _texel(pix, off, w, h, x0 + 1, y0, ext, c))
            + ty * ((1.0 - tx) * _texel(pix, off, w, h, x0, y0 + 1, ext, c)
                    + tx * _texel(pix, off, w, h, x0 + 1, y0 + 1, ext, c)))


@inline
def checker(x, y, z):
    """1.0 or 0.0: Blender's Checker Texture at p (already scaled)."""
    x = (x + 0.000001) * 0.999999
    y = (y + 0.000001) * 0.999999
    z = (z + 0.000001) * 0.999999
    xi = abs(int(math.floor(x)))
    yi = abs(int(math.floor(y)))
    zi = abs(int(math.floor(z)))
    return 1.0 if ((xi % 2 == yi % 2) == (zi % 2 == 1)) else 0.0


@jit
def gradient(mode, x, y, z):
    """Blender's Gradient Texture factor (mode: index into GRADIENT_MODES)."""
    if mode == 0:
        r = x
    elif mode == 1:
        r = max(x, 0.0)
        r = r * r
    elif mode == 2:
        r = min(max(x, 0.0), 1.0)
        t = r * r
        r = 3.0 * t - 2.0 * t * r
    elif mode == 3:
        r = (x + y) * 0.5
    elif mode == 4:
        r = math.atan2(y, x) / (2.0 * math.pi) + 0.5
    else:
        r = max(0.999999 - math.sqrt(x * x + y * y + z * z), 0.0)
        if mode == 5:
            r = r * r
    return min(max(r, 0.0), 1.0)


GRADIENT_MODES = ("LINEAR", "QUADRATIC", "EASING", "DIAGONAL", "RADIAL", "QUADRATIC_SPHERE",
                  "SPHERICAL")


@jit
def magic(depth, x, y, z, distortion):
    """Blender's Magic Texture colour at p (already scaled)."""
    d = distortion
    a = (x + y + z) * 5.0
    xx = math.sin(a)
    yy = math.cos((-x + y - z) * 5.0)
    zz = -math.cos((-x - y + z) * 5.0)
    if depth > 0:
        xx *= d
        yy *= d
        zz *= d
        yy = -math.cos(xx - yy + zz)
        yy *= d
        if depth > 1:
            xx = math.cos(xx - yy - zz)
            xx *= d
            if depth > 2:
                zz = math.sin(-xx - yy - zz)
                zz *= d
                if depth > 3:
                    xx = -math.cos(-xx + yy - zz)
                    xx *= d
                    if depth > 4:
                        yy = -math.sin(-xx + yy + zz)
                        yy *= d
                        if depth > 5:
                            yy = -math.cos(-xx + yy + zz)
                            yy *= d
                            if depth > 6:
                                xx = math.cos(xx + yy + zz)
                                xx *= d
                                if depth > 7:
                                    zz = math.sin(xx + yy - zz)
                                    zz *= d
                                    if depth > 8:
                                        xx = -math.cos(-xx - yy + zz)
                                        xx *= d
                                        if depth > 9:
                                            yy = -math.sin(xx - yy + zz)
                                            yy *= d
    if d != 0.0:
        d *= 2.0
        xx /= d
        yy /= d
        zz /= d
    return 0.5 - xx, 0.5 - yy, 0.5 - zz
