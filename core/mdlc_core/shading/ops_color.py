"""Compiled colour and scalar node functions, as Cycles' SVM defines them
(intern/cycles/kernel/svm/color_util.h, math_util.h, util/color.h): the
Mix blend modes, Math and Vector Math operations, HSV and HSL, Map Range.

The mode numbers are the positions of Blender's enum identifiers in the
tuples below; the add-on's compiler looks them up there.
"""
from __future__ import annotations

import math

from ..jit import inline, jit

MIX_MODES = ("MIX", "DARKEN", "MULTIPLY", "BURN", "LIGHTEN", "SCREEN", "DODGE", "ADD",
             "OVERLAY", "SOFT_LIGHT", "LINEAR_LIGHT", "DIFFERENCE", "EXCLUSION", "SUBTRACT",
             "DIVIDE", "HUE", "SATURATION", "COLOR", "VALUE")
MATH_MODES = ("ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "MULTIPLY_ADD", "POWER", "LOGARITHM",
              "SQRT", "INVERSE_SQRT", "ABSOLUTE", "EXPONENT", "MINIMUM", "MAXIMUM",
              "LESS_THAN", "GREATER_THAN", "SIGN", "COMPARE", "SMOOTH_MIN", "SMOOTH_MAX",
              "ROUND", "FLOOR", "CEIL", "TRUNC", "FRACT", "MODULO", "FLOORED_MODULO", "WRAP",
              "SNAP", "PINGPONG", "SINE", "COSINE", "TANGENT", "ARCSINE", "ARCCOSINE",
              "ARCTANGENT", "ARCTAN2", "SINH", "COSH", "TANH", "RADIANS", "DEGREES")
VECTOR_MATH_MODES = ("ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "MULTIPLY_ADD", "CROSS_PRODUCT",
                     "PROJECT", "REFLECT", "REFRACT", "FACEFORWARD", "DOT_PRODUCT", "DISTANCE",
                     "LENGTH", "SCALE", "NORMALIZE", "ABSOLUTE", "POWER", "SIGN", "MINIMUM",
                     "MAXIMUM", "FLOOR", "CEIL", "FRACTION", "MODULO", "WRAP", "SNAP", "SINE",
                     "COSINE", "TANGENT")
MAP_RANGE_MODES = ("LINEAR", "STEPPED", "SMOOTHSTEP", "SMOOTHERSTEP")
COLOR_MODES = ("RGB", "HSV", "HSL")
FLT_EPSILON = 1.1920929e-07


@inline
def safe_divide(a, b):
    return a / b if b != 0.0 else 0.0


@inline
def safe_modulo(a, b):
    return a - b * math.trunc(a / b) if b != 0.0 else 0.0


@inline
def floored_modulo(a, b):
    return a - math.floor(a / b) * b if b != 0.0 else 0.0


@inline
def wrapf(value, vmax, vmin):
    r = vmax - vmin
    return value - r * math.floor((value - vmin) / r) if r != 0.0 else vmin


@inline
def pingpong(a, b):
    if b == 0.0:
        return 0.0
    x = (a - b) / (b * 2.0)
    return abs((x - math.floor(x)) * b * 2.0 - b)


@inline
def smoothmin(a, b, k):
    if k != 0.0:
        h = max(k - abs(a - b), 0.0) / k
        return min(a, b) - h * h * h * k * (1.0 / 6.0)
    return min(a, b)


@inline
def safe_pow(a, b):
    if a < 0.0 and b != math.floor(b):
        return 0.0
    if a == 0.0 and b < 0.0:
        return 0.0
    return a ** b


@jit
def math_op(mode, a, b, c):
    """Blender's Math node (mode: index into MATH_MODES)."""
    if mode == 0:
        return a + b
    if mode == 1:
        return a - b
    if mode == 2:
        return a * b
    if mode == 3:
        return safe_divide(a, b)
    if mode == 4:
        return a * b + c
    if mode == 5:
        return safe_pow(a, b)
    if mode == 6:
        return math.log(a) / math.log(b) if a > 0.0 and b > 0.0 and b != 1.0 else 0.0
    if mode == 7:
        return math.sqrt(a) if a > 0.0 else 0.0
    if mode == 8:
        return 1.0 / math.sqrt(a) if a > 0.0 else 0.0
    if mode == 9:
        return abs(a)
    if mode == 10:
        return math.exp(min(a, 709.0))
    if mode == 11:
        return min(a, b)
    if mode == 12:
        return max(a, b)
    if mode == 13:
        return 1.0 if a < b else 0.0
    if mode == 14:
        return 1.0 if a > b else 0.0
    if mode == 15:
        return 0.0 if a == 0.0 else (1.0 if a > 0.0 else -1.0)
    if mode == 16:
        return 1.0 if (a == b or abs(a - b) <= max(c, FLT_EPSILON)) else 0.0
    if mode == 17:
        return smoothmin(a, b, c)
    if mode == 18:
        return -smoothmin(-a, -b, c)
    if mode == 19:
        return math.floor(a + 0.5)
    if mode == 20:
        return math.floor(a)
    if mode == 21:
        return math.ceil(a)
    if mode == 22:
        return math.floor(a) if a >= 0.0 else math.ceil(a)
    if mode == 23:
        return a - math.floor(a)
    if mode == 24:
        return safe_modulo(a, b)
    if mode == 25:
        return floored_modulo(a, b)
    if mode == 26:
        return wrapf(a, b, c)
    if mode == 27:
        return math.floor(safe_divide(a, b)) * b
    if mode == 28:
        return pingpong(a, b)
    if mode == 29:
        return math.sin(a)
    if mode == 30:
        return math.cos(a)
    if mode == 31:
        return math.tan(a)
    if mode == 32:
        return math.asin(min(max(a, -1.0), 1.0))
    if mode == 33:
        return math.acos(min(max(a, -1.0), 1.0))
    if mode == 34:
        return math.atan(a)
    if mode == 35:
        return math.atan2(a, b)
    if mode == 36:
        return math.sinh(min(max(a, -709.0), 709.0))
    if mode == 37:
        return math.cosh(min(max(a, -709.0), 709.0))
    if mode == 38:
        return math.tanh(a)
    if mode == 39:
        return a * (math.pi / 180.0)
    if mode == 40:
        return a * (180.0 / math.pi)
    return 0.0


@inline
def rgb_to_hsv(r, g, b):
    cmax = max(r, max(g, b))
    cmin = min(r, min(g, b))
    cdelta = cmax - cmin
    v = cmax
    if cmax != 0.0:
        s = cdelta / cmax
    else:
        s = 0.0
    h = 0.0
    if s != 0.0:
        cr, cg, cb = (cmax - r) / cdelta, (cmax - g) / cdelta, (cmax - b) / cdelta
        if r == cmax:
            h = cb - cg
        elif g == cmax:
            h = 2.0 + cr - cb
        else:
            h = 4.0 + cg - cr
        h /= 6.0
        if h < 0.0:
            h += 1.0
    return h, s, v


@inline
def hsv_to_rgb(h, s, v):
    if s == 0.0:
        return v, v, v
    if h == 1.0:
        h = 0.0
    h *= 6.0
    i = math.floor(h)
    f = h - i
    p = v * (1.0 - s)
    q = v * (1.0 - s * f)
    t = v * (1.0 - s * (1.0 - f))
    if i == 0.0:
        return v, t, p
    if i == 1.0:
        return q, v, p
    if i == 2.0:
        return p, v, t
    if i == 3.0:
        return p, q, v
    if i == 4.0:
        return t, p, v
    return v, p, q


@inline
def rgb_to_hsl(r, g, b):
    cmax = max(r, max(g, b))
    cmin = min(r, min(g, b))
    l = min(1.0, (cmax + cmin) / 2.0)
    if cmax == cmin:
        return 0.0, 0.0, l
    d = cmax - cmin
    s = d / (2.0 - cmax - cmin) if l > 0.5 else d / (cmax + cmin)
    if cmax == r:
        h = (g - b) / d + (6.0 if g < b else 0.0)
    elif cmax == g:
        h = (b - r) / d + 2.0
    else:
        h = (r - g) / d + 4.0
    return h / 6.0, s, l


@inline
def _hue_channel(p, q, t):
    if t < 0.0:
        t += 1.0
    if t > 1.0:
        t -= 1.0
    if t < 1.0 / 6.0:
        return p + (q - p) * 6.0 * t
    if t < 0.5:
        return q
    if t < 2.0 / 3.0:
        return p + (q - p) * (2.0 / 3.0 - t) * 6.0
    return p


@inline
def hsl_to_rgb(h, s, l):
    if s == 0.0:
        return l, l, l
    nr = abs(h * 6.0 - 3.0) - 1.0
    ng = 2.0 - abs(h * 6.0 - 2.0)
    nb = 2.0 - abs(h * 6.0 - 4.0)
    nr, ng, nb = min(max(nr, 0.0), 1.0), min(max(ng, 0.0), 1.0), min(max(nb, 0.0), 1.0)
    chroma = (1.0 - abs(2.0 * l - 1.0)) * s
    return ((nr - 0.5) * chroma + l, (ng - 0.5) * chroma + l, (nb - 0.5) * chroma + l)


@inline
def _lerp(a, b, t):
    return (1.0 - t) * a + t * b


@inline
def _dodge(c1, c2, t):
    if c1 == 0.0:
        return c1
    tmp = 1.0 - t * c2
    if tmp <= 0.0:
        return 1.0
    return min(c1 / tmp, 1.0)


@inline
def _burn(c1, c2, t):
    tmp = (1.0 - t) + t * c2
    if tmp <= 0.0:
        return 0.0
    return min(max(1.0 - (1.0 - c1) / tmp, 0.0), 1.0)


@inline
def _overlay(c1, c2, t):
    tm = 1.0 - t
    if c1 < 0.5:
        return c1 * (tm + 2.0 * t * c2)
    return 1.0 - (tm + 2.0 * t * (1.0 - c2)) * (1.0 - c1)


@inline
def _div(c1, c2, t):
    return (1.0 - t) * c1 + t * c1 / c2 if c2 != 0.0 else c1


@jit
def mix_color(mode, t, r1, g1, b1, r2, g2, b2):
    """Blender's Mix (colour) blend modes (mode: index into MIX_MODES)."""
    if mode == 0:
        return _lerp(r1, r2, t), _lerp(g1, g2, t), _lerp(b1, b2, t)
    if mode == 1:
        return _lerp(r1, min(r1, r2), t), _lerp(g1, min(g1, g2), t), _lerp(b1, min(b1, b2), t)
    if mode == 2:
        return _lerp(r1, r1 * r2, t), _lerp(g1, g1 * g2, t), _lerp(b1, b1 * b2, t)
    if mode == 3:
        return _burn(r1, r2, t), _burn(g1, g2, t), _burn(b1, b2, t)
    if mode == 4:
        return _lerp(r1, max(r1, r2), t), _lerp(g1, max(g1, g2), t), _lerp(b1, max(b1, b2), t)
    if mode == 5:
        tm = 1.0 - t
        return (1.0 - (tm + t * (1.0 - r2)) * (1.0 - r1), 1.0 - (tm + t * (1.0 - g2)) * (1.0 - g1),
                1.0 - (tm + t * (1.0 - b2)) * (1.0 - b1))
    if mode == 6:
        return _dodge(r1, r2, t), _dodge(g1, g2, t), _dodge(b1, b2, t)
    if mode == 7:
        return _lerp(r1, r1 + r2, t), _lerp(g1, g1 + g2, t), _lerp(b1, b1 + b2, t)
    if mode == 8:
        return _overlay(r1, r2, t), _overlay(g1, g2, t), _overlay(b1, b2, t)
    if mode == 9:
        tm = 1.0 - t
        sr, sg, sb = 1.0 - (1.0 - r2) * (1.0 - r1), 1.0 - (1.0 - g2) * (1.0 - g1), 1.0 - (1.0 - b2) * (1.0 - b1)
        return (tm * r1 + t * ((1.0 - r1) * r2 * r1 + r1 * sr),
                tm * g1 + t * ((1.0 - g1) * g2 * g1 + g1 * sg),
                tm * b1 + t * ((1.0 - b1) * b2 * b1 + b1 * sb))
    if mode == 10:
        return r1 + t * (2.0 * r2 - 1.0), g1 + t * (2.0 * g2 - 1.0), b1 + t * (2.0 * b2 - 1.0)
    if mode == 11:
        return _lerp(r1, abs(r1 - r2), t), _lerp(g1, abs(g1 - g2), t), _lerp(b1, abs(b1 - b2), t)
    if mode == 12:
        return (max(_lerp(r1, r1 + r2 - 2.0 * r1 * r2, t), 0.0),
                max(_lerp(g1, g1 + g2 - 2.0 * g1 * g2, t), 0.0),
                max(_lerp(b1, b1 + b2 - 2.0 * b1 * b2, t), 0.0))
    if mode == 13:
        return _lerp(r1, r1 - r2, t), _lerp(g1, g1 - g2, t), _lerp(b1, b1 - b2, t)
    if mode == 14:
        return _div(r1, r2, t), _div(g1, g2, t), _div(b1, b2, t)
    if mode == 15 or mode == 17:
        h2, s2, v2 = rgb_to_hsv(r2, g2, b2)
        if s2 == 0.0:
            return r1, g1, b1
        h, s, v = rgb_to_hsv(r1, g1, b1)
        if mode == 15:
            x, y, z = hsv_to_rgb(h2, s, v)
        else:
            x, y, z = hsv_to_rgb(h2, s2, v)
        return _lerp(r1, x, t), _lerp(g1, y, t), _lerp(b1, z, t)
    if mode == 16:
        h, s, v = rgb_to_hsv(r1, g1, b1)
        if s == 0.0:
            return r1, g1, b1
        h2, s2, v2 = rgb_to_hsv(r2, g2, b2)
        return hsv_to_rgb(h, (1.0 - t) * s + t * s2, v)
    if mode == 18:
        h, s, v = rgb_to_hsv(r1, g1, b1)
        h2, s2, v2 = rgb_to_hsv(r2, g2, b2)
        return hsv_to_rgb(h, s, (1.0 - t) * v + t * v2)
    return 0.0, 0.0, 0.0


@inline
def smoothstep(edge0, edge1, x):
    if x < edge0:
        return 0.0
    if x >= edge1:
        return 1.0
    t = (x - edge0) / (edge1 - edge0)
    return (3.0 - 2.0 * t) * (t * t)


@inline
def smootherstep(edge0, edge1, x):
    t = min(max(safe_divide(x - edge0, edge1 - edge0), 0.0), 1.0)
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


@jit
def map_range(mode, clamp, value, fmin, fmax, tmin, tmax, steps):
    """Blender's Map Range (float; mode: index into MAP_RANGE_MODES)."""
    if fmax == fmin:
        return 0.0
    if mode == 0:
        factor = (value - fmin) / (fmax - fmin)
    elif mode == 1:
        factor = (value - fmin) / (fmax - fmin)
        factor = math.floor(factor * (steps + 1.0)) / steps if steps > 0.0 else 0.0
    elif mode == 2:
        factor = (1.0 - smoothstep(fmax, fmin, value) if fmin > fmax
                  else smoothstep(fmin, fmax, value))
    else:
        factor = (1.0 - smootherstep(fmax, fmin, value) if fmin > fmax
                  else smootherstep(fmin, fmax, value))
    result = tmin + factor * (tmax - tmin)
    if clamp and mode < 2:
        lo, hi = (tmax, tmin) if tmin > tmax else (tmin, tmax)
        result = min(max(result, lo), hi)
    return result


@inline
def fresnel_dielectric_cos(cosi, eta):
    """Unpolarised dielectric Fresnel reflectance (Cycles'
    fresnel_dielectric_cos)."""
    c = abs(cosi)
    g = eta * eta - 1.0 + c * c
    if g > 0.0:
        g = math.sqrt(g)
        a = (g - c) / (g + c)
        b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0)
        return 0.5 * a * a * (1.0 + b * b)
    return 1.0
