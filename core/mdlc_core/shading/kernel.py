"""The shader interpreter: every point of a batch runs its material's
program (opcodes.py) over a register file, and the closures it reaches
add their weights into the point's output row (opcodes.OUT_*).

Conventions: world space, metres; colours scene-linear Rec.709; I is the
unit direction from the point towards the viewer (or the light path's
origin); N the shading normal facing I; Ng the geometric normal facing I;
`smooth` the interpolated corner normal before any flip (Normal Map's
tangent space), back whether the ray met the back face.
"""
from __future__ import annotations

import math

from ..jit import inline, jit
from . import opcodes as op
from .ops_color import (fresnel_dielectric_cos, hsl_to_rgb, hsv_to_rgb, map_range, math_op,
                        mix_color, rgb_to_hsl, rgb_to_hsv, safe_divide, safe_modulo, wrapf)
from .ops_texture import checker, gradient, magic, sample_image

ALPHA_MIN = 0.01  # as bsdf.microfacet.ALPHA_MIN
LUM_R, LUM_G, LUM_B = 0.2126, 0.7152, 0.0722


@inline
def _albedo(a_tab, b_tab, cos_o, alpha):
    """(A, B) of the GGX lobe, bilinear in the tables (bsdf.microfacet.lobe_albedo)."""
    n = a_tab.shape[0]
    x = min(max(cos_o * n - 0.5, 0.0), n - 1.0)
    y = min(max(math.sqrt(alpha) * n - 0.5, 0.0), n - 1.0)
    x0 = min(int(x), n - 2)
    y0 = min(int(y), n - 2)
    fx, fy = x - x0, y - y0
    return _bilinear(a_tab, x0, y0, fx, fy), _bilinear(b_tab, x0, y0, fx, fy)


@inline
def _bilinear(tab, x0, y0, fx, fy):
    return ((tab[x0, y0] * (1 - fy) + tab[x0, y0 + 1] * fy) * (1 - fx)
            + (tab[x0 + 1, y0] * (1 - fy) + tab[x0 + 1, y0 + 1] * fy) * fx)


@inline
def _add_normal(out, k, w, x, y, z):
    """A closure's normal, weighted, into the point's shading normal sum."""
    out[k, op.OUT_NORMAL] += w * x
    out[k, op.OUT_NORMAL + 1] += w * y
    out[k, op.OUT_NORMAL + 2] += w * z


@inline
def _normalize(x, y, z):
    n = math.sqrt(x * x + y * y + z * z)
    if n > 0.0:
        return x / n, y / n, z / n
    return 0.0, 0.0, 0.0


@jit
def _rotate_euler(x, y, z, rx, ry, rz, inverse):
    """Rotate (x, y, z) by Blender's XYZ Euler angles (R = Rz Ry Rx), or
    by the inverse rotation."""
    cx, sx = math.cos(rx), math.sin(rx)
    cy, sy = math.cos(ry), math.sin(ry)
    cz, sz = math.cos(rz), math.sin(rz)
    m00, m01, m02 = cy * cz, sx * sy * cz - cx * sz, cx * sy * cz + sx * sz
    m10, m11, m12 = cy * sz, sx * sy * sz + cx * cz, cx * sy * sz - sx * cz
    m20, m21, m22 = -sy, sx * cy, cx * cy
    if inverse:
        return (m00 * x + m10 * y + m20 * z, m01 * x + m11 * y + m21 * z,
                m02 * x + m12 * y + m22 * z)
    return (m00 * x + m01 * y + m02 * z, m10 * x + m11 * y + m12 * z,
            m20 * x + m21 * y + m22 * z)


@jit
def _ramp(data, base, size, f, interpolate):
    """A baked table of `size` RGBA entries at data[base:] (Cycles'
    rgb_ramp_lookup, without extrapolation): returns (r, g, b, a)."""
    f = min(max(f, 0.0), 1.0) * (size - 1)
    i = min(max(int(f), 0), size - 1)
    t = f - i
    r, g, b, a = data[base + 4 * i], data[base + 4 * i + 1], data[base + 4 * i + 2], data[base + 4 * i + 3]
    if t > 0.0 and interpolate:
        j = base + 4 * (i + 1)
        r, g, b, a = (1 - t) * r + t * data[j], (1 - t) * g + t * data[j + 1], \
            (1 - t) * b + t * data[j + 2], (1 - t) * a + t * data[j + 3]
    return r, g, b, a


@jit
def _vector_math(mode, ax, ay, az, bx, by, bz, cx, cy, cz, s):
    """Vector Math (mode: index into ops_color.VECTOR_MATH_MODES): (x, y, z, value)."""
    if mode == 0:
        return ax + bx, ay + by, az + bz, 0.0
    if mode == 1:
        return ax - bx, ay - by, az - bz, 0.0
    if mode == 2:
        return ax * bx, ay * by, az * bz, 0.0
    if mode == 3:
        return safe_divide(ax, bx), safe_divide(ay, by), safe_divide(az, bz), 0.0
    if mode == 4:
        return ax * bx + cx, ay * by + cy, az * bz + cz, 0.0
    if mode == 5:
        return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx, 0.0
    if mode == 6:
        bb = bx * bx + by * by + bz * bz
        k = (ax * bx + ay * by + az * bz) / bb if bb != 0.0 else 0.0
        return k * bx, k * by, k * bz, 0.0
    if mode == 7:
        nx, ny, nz = _normalize(bx, by, bz)
        d = 2.0 * (ax * nx + ay * ny + az * nz)
        return ax - d * nx, ay - d * ny, az - d * nz, 0.0
    if mode == 8:
        nx, ny, nz = _normalize(bx, by, bz)
        d = nx * ax + ny * ay + nz * az
        k = 1.0 - s * s * (1.0 - d * d)
        if k < 0.0:
            return 0.0, 0.0, 0.0, 0.0
        q = s * d + math.sqrt(k)
        return s * ax - q * nx, s * ay - q * ny, s * az - q * nz, 0.0
    if mode == 9:
        if cx * bx + cy * by + cz * bz < 0.0:
            return ax, ay, az, 0.0
        return -ax, -ay, -az, 0.0
    if mode == 10:
        return 0.0, 0.0, 0.0, ax * bx + ay * by + az * bz
    if mode == 11:
        dx, dy, dz = ax - bx, ay - by, az - bz
        return 0.0, 0.0, 0.0, math.sqrt(dx * dx + dy * dy + dz * dz)
    if mode == 12:
        return 0.0, 0.0, 0.0, math.sqrt(ax * ax + ay * ay + az * az)
    if mode == 13:
        return ax * s, ay * s, az * s, 0.0
    if mode == 14:
        x, y, z = _normalize(ax, ay, az)
        return x, y, z, 0.0
    if mode == 15:
        return abs(ax), abs(ay), abs(az), 0.0
    if mode == 16:
        return math_op(5, ax, bx, 0.0), math_op(5, ay, by, 0.0), math_op(5, az, bz, 0.0), 0.0
    if mode == 17:
        return math_op(15, ax, 0.0, 0.0), math_op(15, ay, 0.0, 0.0), math_op(15, az, 0.0, 0.0), 0.0
    if mode == 18:
        return min(ax, bx), min(ay, by), min(az, bz), 0.0
    if mode == 19:
        return max(ax, bx), max(ay, by), max(az, bz), 0.0
    if mode == 20:
        return math.floor(ax), math.floor(ay), math.floor(az), 0.0
    if mode == 21:
        return math.ceil(ax), math.ceil(ay), math.ceil(az), 0.0
    if mode == 22:
        return ax - math.floor(ax), ay - math.floor(ay), az - math.floor(az), 0.0
    if mode == 23:
        return safe_modulo(ax, bx), safe_modulo(ay, by), safe_modulo(az, bz), 0.0
    if mode == 24:
        return wrapf(ax, bx, cx), wrapf(ay, by, cy), wrapf(az, bz, cz), 0.0
    if mode == 25:
        return (math.floor(safe_divide(ax, bx)) * bx, math.floor(safe_divide(ay, by)) * by,
                math.floor(safe_divide(az, bz)) * bz, 0.0)
    if mode == 26:
        return math.sin(ax), math.sin(ay), math.sin(az), 0.0
    if mode == 27:
        return math.cos(ax), math.cos(ay), math.cos(az), 0.0
    if mode == 28:
        return math.tan(ax), math.tan(ay), math.tan(az), 0.0
    return 0.0, 0.0, 0.0, 0.0


@jit
def _principled(r, blk, w, ix, iy, iz, a_tab, b_tab, out, k):
    """Add a Principled BSDF of weight w (registers r[blk:], opcodes.P_*)
    into out[k]: a Lambert base (dielectric part) under a GGX layer of F0
    from IOR x 2 x Specular IOR Level x tint, or F0 = base for metals,
    the base scaled by 1 - E(cos_o) (Cycles' albedo scaling); a coat adds
    its own F0 (from the coat IOR) into the one GGX lobe and scales and
    tints what lies under it; alpha < 1 makes the rest transparent."""
    alpha_in = min(max(r[blk + op.P_ALPHA], 0.0), 1.0)
    if alpha_in < 1.0:
        t = w * (1.0 - alpha_in)
        out[k, op.OUT_TRANSPARENT] += t
        out[k, op.OUT_TRANSPARENT + 1] += t
        out[k, op.OUT_TRANSPARENT + 2] += t
    w = w * alpha_in
    if w == 0.0:
        return
    br, bg, bb = r[blk + op.P_BASE], r[blk + op.P_BASE + 1], r[blk + op.P_BASE + 2]
    br, bg, bb = max(br, 0.0), max(bg, 0.0), max(bb, 0.0)
    metal = min(max(r[blk + op.P_METALLIC], 0.0), 1.0)
    rough = min(max(r[blk + op.P_ROUGHNESS], 0.0), 1.0)
    alpha = max(rough * rough, ALPHA_MIN)
    ior = r[blk + op.P_IOR]
    if not ior >= 1.0:
        ior = 1.0
    level = max(r[blk + op.P_SPECULAR_LEVEL], 0.0)
    f0s = ((ior - 1.0) / (ior + 1.0)) ** 2 * 2.0 * level
    spec = min(f0s, 1.0)
    nx, ny, nz = _normalize(r[blk + op.P_NORMAL], r[blk + op.P_NORMAL + 1], r[blk + op.P_NORMAL + 2])
    cos_o = min(max(nx * ix + ny * iy + nz * iz, 0.0), 1.0)
    tr = r[blk + op.P_SPECULAR_TINT]
    tg = r[blk + op.P_SPECULAR_TINT + 1]
    tb = r[blk + op.P_SPECULAR_TINT + 2]
    fdr, fdg, fdb = spec * tr, spec * tg, spec * tb
    a, b = _albedo(a_tab, b_tab, cos_o, alpha)
    layer = 0.0
    if spec > 0.0:
        layer = min(max((fdr * LUM_R + fdg * LUM_G + fdb * LUM_B) * a + b, 0.0), 1.0)
    # The coat: its own Fresnel F0, tint over everything beneath.
    coat = min(max(r[blk + op.P_COAT_WEIGHT], 0.0), 1.0)
    under_r = under_g = under_b = 1.0
    coat_f0 = 0.0
    coat_alpha = ALPHA_MIN
    if coat > 0.0:
        cior = max(r[blk + op.P_COAT_IOR], 1.0)
        coat_f0 = ((cior - 1.0) / (cior + 1.0)) ** 2
        cr = min(max(r[blk + op.P_COAT_ROUGHNESS], 0.0), 1.0)
        coat_alpha = max(cr * cr, ALPHA_MIN)
        ca, cb = _albedo(a_tab, b_tab, cos_o, coat_alpha)
        e_coat = min(max(coat_f0 * ca + cb, 0.0), 1.0)
        keep = 1.0 - coat * e_coat
        under_r = keep * (1.0 - coat + coat * max(r[blk + op.P_COAT_TINT], 0.0))
        under_g = keep * (1.0 - coat + coat * max(r[blk + op.P_COAT_TINT + 1], 0.0))
        under_b = keep * (1.0 - coat + coat * max(r[blk + op.P_COAT_TINT + 2], 0.0))
    dw = w * (1.0 - metal) * (1.0 - layer)
    out[k, op.OUT_DIFFUSE] += dw * br * under_r
    out[k, op.OUT_DIFFUSE + 1] += dw * bg * under_g
    out[k, op.OUT_DIFFUSE + 2] += dw * bb * under_b
    f0r = ((1.0 - metal) * fdr + metal * br) * under_r
    f0g = ((1.0 - metal) * fdg + metal * bg) * under_g
    f0b = ((1.0 - metal) * fdb + metal * bb) * under_b
    white = (1.0 - metal) * (1.0 if spec > 0.0 else 0.0) + metal
    under = under_r * LUM_R + under_g * LUM_G + under_b * LUM_B
    out[k, op.OUT_F0] += w * (f0r + coat * coat_f0)
    out[k, op.OUT_F0 + 1] += w * (f0g + coat * coat_f0)
    out[k, op.OUT_F0 + 2] += w * (f0b + coat * coat_f0)
    out[k, op.OUT_WHITE] += w * (white * under + coat)
    ws = w * (white * under + coat)
    if ws > 0.0:
        out[k, op.OUT_ALPHA] += w * (white * under * alpha + coat * coat_alpha)
        out[k, op.OUT_SPEC_WEIGHT] += ws
    out[k, op.OUT_GLOSSY] += w * (f0r * a + white * under * b)
    out[k, op.OUT_GLOSSY + 1] += w * (f0g * a + white * under * b)
    out[k, op.OUT_GLOSSY + 2] += w * (f0b * a + white * under * b)
    s = r[blk + op.P_EMISSION_STRENGTH]
    out[k, op.OUT_EMISSION] += w * max(r[blk + op.P_EMISSION], 0.0) * s
    out[k, op.OUT_EMISSION + 1] += w * max(r[blk + op.P_EMISSION + 1], 0.0) * s
    out[k, op.OUT_EMISSION + 2] += w * max(r[blk + op.P_EMISSION + 2], 0.0) * s
    _add_normal(out, k, w, nx, ny, nz)
    out[k, op.OUT_BASE] += w * br
    out[k, op.OUT_BASE + 1] += w * bg
    out[k, op.OUT_BASE + 2] += w * bb


@jit
def _normal_map(space, cr, cg, cb, strength, ch, attr, k, sx, sy, sz, nx, ny, nz, back):
    """Blender's Normal Map node (svm_node_normal_map): tangent space from
    the UV map's tangent channels (world xyz, sign) and the unflipped
    interpolated normal `s`; object and world spaces as world (the
    object's rotation is in the tangents already for tangent space)."""
    x, y, z = 2.0 * (cr - 0.5), 2.0 * (cg - 0.5), 2.0 * (cb - 0.5)
    if space == 0:
        if ch < 0:
            return nx, ny, nz
        tx, ty, tz, sign = attr[k, ch], attr[k, ch + 1], attr[k, ch + 2], attr[k, ch + 3]
        bx = sign * (sy * tz - sz * ty)
        by = sign * (sz * tx - sx * tz)
        bz = sign * (sx * ty - sy * tx)
        ox, oy, oz = _normalize(x * tx + y * bx + z * sx, x * ty + y * by + z * sy,
                                x * tz + y * bz + z * sz)
    else:
        if space == 3 or space == 4:
            y, z = -y, -z
        ox, oy, oz = _normalize(x, y, z)
    if back:
        ox, oy, oz = -ox, -oy, -oz
    if strength != 1.0:
        st = max(strength, 0.0)
        ox, oy, oz = _normalize(nx + (ox - nx) * st, ny + (oy - ny) * st, nz + (oz - nz) * st)
    if ox == 0.0 and oy == 0.0 and oz == 0.0:
        return nx, ny, nz
    return ox, oy, oz


@jit
def run_programs(code, start, reg_start, registers, data, data_start, image_base, image_index,
                 attr_base, attr_index, pix, img_meta, a_tab, b_tab, program, P, N, Ng, I,
                 back, smooth, attr, dattr, obj, dobj, gen, dgen, dP, info, ray_flags, regs,
                 out):
    """Run each point's program (program (n,) index into the table, -1:
    none) and write its closure sums into out (n, OUT_SIZE), zeroed here.
    attr (n, C) the Geometry's attribute channels at the points, dattr,
    dobj, dgen, dP (n, 2, C or 3) their changes along the bump
    differentials (read only by programs that bump), info (n, 5) object
    location xyz, random, index; regs (max registers,) scratch."""
    n = len(program)
    for k in range(n):
        for c in range(out.shape[1]):
            out[k, c] = 0.0
        p = program[k]
        if p < 0:
            continue
        r0 = reg_start[p]
        nreg = reg_start[p + 1] - r0
        for i in range(nreg):
            regs[i] = registers[r0 + i]
        dbase = data_start[p]
        ix, iy, iz = I[k, 0], I[k, 1], I[k, 2]
        for pc in range(start[p], start[p + 1]):
            o = code[pc, 0]
            a1, a2, a3, a4, a5, a6, a7 = (code[pc, 1], code[pc, 2], code[pc, 3], code[pc, 4],
                                          code[pc, 5], code[pc, 6], code[pc, 7])
            if o == op.IN_POSITION:
                for c in range(3):
                    regs[a1 + c] = P[k, c] + (dP[k, a2 - 1, c] if a2 > 0 else 0.0)
            elif o == op.IN_NORMAL:
                for c in range(3):
                    regs[a1 + c] = N[k, c]
            elif o == op.IN_GNORMAL:
                for c in range(3):
                    regs[a1 + c] = Ng[k, c]
            elif o == op.IN_INCOMING:
                for c in range(3):
                    regs[a1 + c] = I[k, c]
            elif o == op.IN_BACKFACING:
                regs[a1] = 1.0 if back[k] else 0.0
            elif o == op.IN_ATTR:
                ch = attr_index[attr_base[p] + a3]
                for c in range(a4):
                    if ch < 0:
                        regs[a1 + c] = 0.0
                    else:
                        regs[a1 + c] = attr[k, ch + c] + (dattr[k, a2 - 1, ch + c] if a2 > 0 else 0.0)
            elif o == op.IN_OBJECT:
                for c in range(3):
                    regs[a1 + c] = obj[k, c] + (dobj[k, a2 - 1, c] if a2 > 0 else 0.0)
            elif o == op.IN_GENERATED:
                for c in range(3):
                    regs[a1 + c] = gen[k, c] + (dgen[k, a2 - 1, c] if a2 > 0 else 0.0)
            elif o == op.IN_OBJECT_INFO:
                for c in range(3):
                    regs[a1 + c] = info[k, c]
                regs[a2] = info[k, 3]
                regs[a3] = info[k, 4]
            elif o == op.IN_RAY:
                regs[a1] = 1.0 if (ray_flags & a2) != 0 else 0.0
            elif o == op.MATH:
                v = math_op(a1, regs[a3], regs[a4], regs[a5])
                regs[a2] = min(max(v, 0.0), 1.0) if a6 else v
            elif o == op.VECTOR_MATH:
                x, y, z, val = _vector_math(a1, regs[a4], regs[a4 + 1], regs[a4 + 2],
                                            regs[a5], regs[a5 + 1], regs[a5 + 2],
                                            regs[a6], regs[a6 + 1], regs[a6 + 2], regs[a7])
                regs[a2], regs[a2 + 1], regs[a2 + 2] = x, y, z
                regs[a3] = val
            elif o == op.MIX_FLOAT:
                t = regs[a2]
                if a5:
                    t = min(max(t, 0.0), 1.0)
                regs[a1] = (1.0 - t) * regs[a3] + t * regs[a4]
            elif o == op.MIX_VECTOR:
                for c in range(3):
                    t = regs[a2 + c] if a6 else regs[a2]
                    if a5:
                        t = min(max(t, 0.0), 1.0)
                    regs[a1 + c] = (1.0 - t) * regs[a3 + c] + t * regs[a4 + c]
            elif o == op.MIX_COLOR:
                t = regs[a3]
                if a6:
                    t = min(max(t, 0.0), 1.0)
                x, y, z = mix_color(a1, t, regs[a4], regs[a4 + 1], regs[a4 + 2],
                                    regs[a5], regs[a5 + 1], regs[a5 + 2])
                if a7:
                    x, y, z = min(max(x, 0.0), 1.0), min(max(y, 0.0), 1.0), min(max(z, 0.0), 1.0)
                regs[a2], regs[a2 + 1], regs[a2 + 2] = x, y, z
            elif o == op.COPY3:
                x, y, z = regs[a2], regs[a3], regs[a4]
                regs[a1], regs[a1 + 1], regs[a1 + 2] = x, y, z
            elif o == op.SEPARATE_COLOR:
                if a1 == 1:
                    x, y, z = rgb_to_hsv(regs[a3], regs[a3 + 1], regs[a3 + 2])
                elif a1 == 2:
                    x, y, z = rgb_to_hsl(regs[a3], regs[a3 + 1], regs[a3 + 2])
                else:
                    x, y, z = regs[a3], regs[a3 + 1], regs[a3 + 2]
                regs[a2], regs[a2 + 1], regs[a2 + 2] = x, y, z
            elif o == op.COMBINE_COLOR:
                if a1 == 1:
                    x, y, z = hsv_to_rgb(regs[a3], regs[a4], regs[a5])
                elif a1 == 2:
                    x, y, z = hsl_to_rgb(regs[a3], regs[a4], regs[a5])
                else:
                    x, y, z = regs[a3], regs[a4], regs[a5]
                regs[a2], regs[a2 + 1], regs[a2 + 2] = x, y, z
            elif o == op.INVERT:
                t = regs[a2]
                for c in range(3):
                    v = regs[a3 + c]
                    regs[a1 + c] = (1.0 - t) * v + t * (1.0 - v)
            elif o == op.RGB_TO_BW:
                regs[a1] = LUM_R * regs[a2] + LUM_G * regs[a2 + 1] + LUM_B * regs[a2 + 2]
            elif o == op.HSV:
                cr, cg, cb = regs[a6], regs[a6 + 1], regs[a6 + 2]
                h, s, v = rgb_to_hsv(cr, cg, cb)
                h = h + regs[a2] + 0.5
                h = h - math.floor(h)
                s = min(max(s * regs[a3], 0.0), 1.0)
                v = v * regs[a4]
                x, y, z = hsv_to_rgb(h, s, v)
                t = regs[a5]
                regs[a1] = max((1.0 - t) * cr + t * x, 0.0)
                regs[a1 + 1] = max((1.0 - t) * cg + t * y, 0.0)
                regs[a1 + 2] = max((1.0 - t) * cb + t * z, 0.0)
            elif o == op.BRIGHT_CONTRAST:
                ca = 1.0 + regs[a4]
                cb = regs[a3] - regs[a4] * 0.5
                for c in range(3):
                    regs[a1 + c] = max(ca * regs[a2 + c] + cb, 0.0)
            elif o == op.GAMMA:
                g = regs[a3]
                for c in range(3):
                    v = regs[a2 + c]
                    if g == 0.0:
                        regs[a1 + c] = 1.0
                    else:
                        regs[a1 + c] = v ** g if v > 0.0 else v
            elif o == op.MAP_RANGE:
                regs[a2] = map_range(a1 & 15, a1 >> 4, regs[a3], regs[a4], regs[a4 + 1],
                                     regs[a4 + 2], regs[a4 + 3], regs[a4 + 4])
            elif o == op.MOVE:
                for c in range(a3):
                    regs[a1 + c] = regs[a2 + c]
            elif o == op.CLAMP:
                lo, hi = regs[a4], regs[a5]
                if a1 == 1 and lo > hi:
                    lo, hi = hi, lo
                regs[a2] = min(max(regs[a3], lo), hi)
            elif o == op.RAMP:
                x, y, z, w = _ramp(data, dbase + a4, a5, regs[a3], a6 != 0)
                regs[a1], regs[a1 + 1], regs[a1 + 2] = x, y, z
                regs[a2] = w
            elif o == op.MAPPING:
                vx, vy, vz = regs[a3], regs[a3 + 1], regs[a3 + 2]
                lx, ly, lz = regs[a4], regs[a4 + 1], regs[a4 + 2]
                rx, ry, rz = regs[a5], regs[a5 + 1], regs[a5 + 2]
                sx, sy, sz = regs[a6], regs[a6 + 1], regs[a6 + 2]
                if a1 == 0:
                    x, y, z = _rotate_euler(vx * sx, vy * sy, vz * sz, rx, ry, rz, False)
                    x, y, z = x + lx, y + ly, z + lz
                elif a1 == 1:
                    x, y, z = _rotate_euler(vx - lx, vy - ly, vz - lz, rx, ry, rz, True)
                    x, y, z = safe_divide(x, sx), safe_divide(y, sy), safe_divide(z, sz)
                elif a1 == 2:
                    x, y, z = _rotate_euler(vx * sx, vy * sy, vz * sz, rx, ry, rz, False)
                else:
                    x, y, z = _rotate_euler(safe_divide(vx, sx), safe_divide(vy, sy),
                                            safe_divide(vz, sz), rx, ry, rz, False)
                    x, y, z = _normalize(x, y, z)
                regs[a2], regs[a2 + 1], regs[a2 + 2] = x, y, z
            elif o == op.FRESNEL:
                eta = max(regs[a2], 1e-5)
                if back[k]:
                    eta = 1.0 / eta
                nx, ny, nz = regs[a3], regs[a3 + 1], regs[a3 + 2]
                regs[a1] = fresnel_dielectric_cos(ix * nx + iy * ny + iz * nz, eta)
            elif o == op.LAYER_WEIGHT:
                blend = min(max(regs[a3], 0.0), 1.0 - 1e-5)
                nx, ny, nz = regs[a4], regs[a4 + 1], regs[a4 + 2]
                cosi = ix * nx + iy * ny + iz * nz
                eta = max(1.0 - blend, 1e-5)
                eta = eta if back[k] else 1.0 / eta
                regs[a1] = fresnel_dielectric_cos(cosi, eta)
                c = abs(cosi)
                if blend != 0.5:
                    e = 2.0 * blend if blend < 0.5 else 0.5 / (1.0 - blend)
                    c = c ** e
                regs[a2] = 1.0 - c
            elif o == op.NORMAL_MAP:
                ch = attr_index[attr_base[p] + a5] if a5 >= 0 else -1
                x, y, z = _normal_map(a1, regs[a3], regs[a3 + 1], regs[a3 + 2], regs[a4], ch,
                                      attr, k, smooth[k, 0], smooth[k, 1], smooth[k, 2],
                                      N[k, 0], N[k, 1], N[k, 2], back[k])
                regs[a2], regs[a2 + 1], regs[a2 + 2] = x, y, z
            elif o == op.BUMP:
                nx, ny, nz = regs[a7], regs[a7 + 1], regs[a7 + 2]
                d1x, d1y, d1z = dP[k, 0, 0], dP[k, 0, 1], dP[k, 0, 2]
                d2x, d2y, d2z = dP[k, 1, 0], dP[k, 1, 1], dP[k, 1, 2]
                rxx, rxy, rxz = d2y * nz - d2z * ny, d2z * nx - d2x * nz, d2x * ny - d2y * nx
                ryx, ryy, ryz = ny * d1z - nz * d1y, nz * d1x - nx * d1z, nx * d1y - ny * d1x
                det = d1x * rxx + d1y * rxy + d1z * rxz
                hc, hx, hy = regs[a4], regs[a5], regs[a6]
                gx = (hx - hc) * rxx + (hy - hc) * ryx
                gy = (hx - hc) * rxy + (hy - hc) * ryy
                gz = (hx - hc) * rxz + (hy - hc) * ryz
                dist = regs[a3]
                sdet = 1.0 if det > 0.0 else (-1.0 if det < 0.0 else 0.0)
                adet = abs(det)
                x, y, z = _normalize(adet * nx - dist * sdet * gx, adet * ny - dist * sdet * gy,
                                     adet * nz - dist * sdet * gz)
                st = max(regs[a2], 0.0)
                if x == 0.0 and y == 0.0 and z == 0.0:
                    x, y, z = nx, ny, nz
                else:
                    x, y, z = _normalize(st * x + (1.0 - st) * nx, st * y + (1.0 - st) * ny,
                                         st * z + (1.0 - st) * nz)
                regs[a1], regs[a1 + 1], regs[a1 + 2] = x, y, z
            elif o == op.TEX_IMAGE:
                img = image_index[image_base[p] + a4]
                off, w, h = img_meta[img, 0], img_meta[img, 1], img_meta[img, 2]
                interp, ext = a5 & 3, (a5 >> 2) & 3
                u, v = regs[a3], regs[a3 + 1]
                cr = sample_image(pix, off, w, h, u, v, interp, ext, 0)
                cg = sample_image(pix, off, w, h, u, v, interp, ext, 1)
                cb = sample_image(pix, off, w, h, u, v, interp, ext, 2)
                ca = sample_image(pix, off, w, h, u, v, interp, ext, 3)
                if a5 & op.IMAGE_PREMULTIPLY:
                    cr, cg, cb = cr * ca, cg * ca, cb * ca
                regs[a1], regs[a1 + 1], regs[a1 + 2] = cr, cg, cb
                regs[a2] = ca
            elif o == op.TEX_CHECKER:
                s = regs[a6]
                f = checker(regs[a3] * s, regs[a3 + 1] * s, regs[a3 + 2] * s)
                src = a4 if f == 1.0 else a5
                regs[a1], regs[a1 + 1], regs[a1 + 2] = regs[src], regs[src + 1], regs[src + 2]
                regs[a2] = f
            elif o == op.TEX_GRADIENT:
                f = gradient(a1, regs[a4], regs[a4 + 1], regs[a4 + 2])
                regs[a2], regs[a2 + 1], regs[a2 + 2] = f, f, f
                regs[a3] = f
            elif o == op.TEX_MAGIC:
                s = regs[a5]
                x, y, z = magic(a1, regs[a4] * s, regs[a4 + 1] * s, regs[a4 + 2] * s, regs[a6])
                regs[a2], regs[a2 + 1], regs[a2 + 2] = x, y, z
                regs[a3] = (x + y + z) * (1.0 / 3.0)
            elif o == op.CLOSURE_PRINCIPLED:
                _principled(regs, a2, regs[a1], ix, iy, iz, a_tab, b_tab, out, k)
            elif o == op.CLOSURE_DIFFUSE:
                w = regs[a1]
                x, y, z = _normalize(regs[a3], regs[a3 + 1], regs[a3 + 2])
                for c in range(3):
                    out[k, op.OUT_DIFFUSE + c] += w * max(regs[a2 + c], 0.0)
                    out[k, op.OUT_BASE + c] += w * max(regs[a2 + c], 0.0)
                _add_normal(out, k, w, x, y, z)
            elif o == op.CLOSURE_GLOSSY:
                w = regs[a1]
                rough = min(max(regs[a3], 0.0), 1.0)
                alpha = max(rough * rough, ALPHA_MIN)
                x, y, z = _normalize(regs[a4], regs[a4 + 1], regs[a4 + 2])
                cos_o = min(max(x * ix + y * iy + z * iz, 0.0), 1.0)
                ga, gb = _albedo(a_tab, b_tab, cos_o, alpha)
                for c in range(3):
                    col = max(regs[a2 + c], 0.0)
                    out[k, op.OUT_F0 + c] += w * col
                    out[k, op.OUT_GLOSSY + c] += w * col * (ga + gb)
                    out[k, op.OUT_BASE + c] += w * col
                lum = (LUM_R * max(regs[a2], 0.0) + LUM_G * max(regs[a2 + 1], 0.0)
                       + LUM_B * max(regs[a2 + 2], 0.0))
                out[k, op.OUT_WHITE] += w * lum  # F = colour: white carries its luminance
                out[k, op.OUT_ALPHA] += w * alpha
                out[k, op.OUT_SPEC_WEIGHT] += w
                _add_normal(out, k, w, x, y, z)
            elif o == op.CLOSURE_EMISSION:
                w = regs[a1] * regs[a3]
                for c in range(3):
                    out[k, op.OUT_EMISSION + c] += w * max(regs[a2 + c], 0.0)
            elif o == op.CLOSURE_TRANSPARENT:
                w = regs[a1]
                for c in range(3):
                    out[k, op.OUT_TRANSPARENT + c] += w * max(regs[a2 + c], 0.0)
            elif o == op.CLOSURE_HOLDOUT:
                out[k, op.OUT_HOLDOUT] += regs[a1]
            elif o == op.CLOSURE_TRANSLUCENT or o == op.CLOSURE_GLASS:
                w = regs[a1]
                for c in range(3):
                    out[k, op.OUT_BASE + c] += w * max(regs[a2 + c], 0.0)
                nr = a3 if o == op.CLOSURE_TRANSLUCENT else a5
                x, y, z = _normalize(regs[nr], regs[nr + 1], regs[nr + 2])
                _add_normal(out, k, w, x, y, z)
