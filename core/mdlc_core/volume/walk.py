"""The walk of a ray through the media, compiled (numba).

A ray's media are found from the boundary triangles it crosses over (0,
inf), not only up to its end, so that a ray starting or ending inside a
medium knows it: crossing a boundary against its outward normal enters
the medium, along it leaves; a medium whose first crossing on the ray is
a leaving one held the origin (nested copies count up). Between
crossings a homogeneous medium's coefficients are constant; a grid
medium's (MediaArrays.grid_of) are its coefficients per unit density
times the density of the voxel the ray is in (nearest voxel: piecewise
constant, walked voxel by voxel), so optical depth, transmittance and
emission along a segment are exact sums of per-interval terms, and a
distance sample inverts a piecewise linear optical depth.

Boundary scenes are Embree scenes of the placements that bound media
(tracer.Tracer.boundary_arrays): handles (S,), the time instant each
serves (-1: always), and per instance the first Geometry row of its
triangles (starts[offset[s] + instID] + primID is the row hit).
"""
from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from ..jit import inline, jit
from ..trace.embree import INVALID, _call

MAX_CROSSINGS = 128  # boundary crossings a ray records (more are ignored)
MAX_VOXEL_STEPS = 1 << 16  # voxels a ray walks at most through grids

Boundaries = namedtuple("Boundaries", ["fn", "handles", "scene_time", "offset", "starts",
                                       "vertices", "triangles", "row_medium"])
MediaArrays = namedtuple("MediaArrays", [
    "extinction", "scattering", "anisotropy", "emission", "emission_even", "world", "grid_of",
    "grid_offset", "grid_dims", "grid_xform", "values"])
Scratch = namedtuple("Scratch", ["ev_t", "ev_m", "ev_s", "depth", "prefix", "cur", "local",
                                 "emit", "tau", "gathered", "f", "u", "record"])


def scratch(media: int, record) -> Scratch:
    """Work arrays of the loops for one thread: crossing distances, media
    and signs, per-medium depths and counts, the current coefficients (8:
    sigma_t rgb, sigma_s rgb, sigma_s luminance, its product with g) of the
    homogeneous media and with the grids', emission, optical depth and
    gathered emission (rgb); record: trace.embree.scratch()."""
    _, f, u, address = record
    return Scratch(np.zeros(MAX_CROSSINGS + 1), np.zeros(MAX_CROSSINGS + 1, np.int64),
                   np.zeros(MAX_CROSSINGS + 1, np.int64), np.zeros(media, np.int64),
                   np.zeros(media, np.int64), np.zeros(8), np.zeros(8), np.zeros(3),
                   np.zeros(3), np.zeros(3), f, u, address)


@inline
def _crossings(b, ox, oy, oz, dx, dy, dz, when, w):
    """The boundary crossings of one ray over (0, inf), sorted by distance:
    w.ev_t (t, m), w.ev_m (medium), w.ev_s (+1 entering, -1 leaving);
    returns their number."""
    n = 0
    f, u = w.f, w.u
    for s in range(len(b.handles)):
        if b.scene_time[s] >= 0 and b.scene_time[s] != when:
            continue
        tnear = 0.0
        for _ in range(4 * MAX_CROSSINGS):
            f[0], f[1], f[2], f[3] = ox, oy, oz, tnear
            f[4], f[5], f[6], f[7] = dx, dy, dz, 0.0
            f[8] = 3.0e38
            u[9], u[10], u[11] = INVALID, 0, 0
            u[17], u[18], u[19] = INVALID, INVALID, INVALID
            _call(b.fn, b.handles[s], w.record)
            if u[18] == INVALID:
                break
            t = float(f[8])
            row = b.starts[b.offset[s] + u[19]] + u[17]
            tnear = t * (1.0 + 1e-6) + 1e-6
            m = b.row_medium[row]
            if m < 0 or n >= MAX_CROSSINGS:
                continue
            vt, tri = b.vertices, b.triangles
            a, bb, c = tri[row, 0], tri[row, 1], tri[row, 2]
            e1x, e1y, e1z = vt[bb, 0] - vt[a, 0], vt[bb, 1] - vt[a, 1], vt[bb, 2] - vt[a, 2]
            e2x, e2y, e2z = vt[c, 0] - vt[a, 0], vt[c, 1] - vt[a, 1], vt[c, 2] - vt[a, 2]
            nx, ny, nz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
            sign = 1 if nx * dx + ny * dy + nz * dz < 0.0 else -1
            i = n  # insertion into the sorted list
            while i > 0 and w.ev_t[i - 1] > t:
                w.ev_t[i], w.ev_m[i], w.ev_s[i] = w.ev_t[i - 1], w.ev_m[i - 1], w.ev_s[i - 1]
                i -= 1
            w.ev_t[i], w.ev_m[i], w.ev_s[i] = t, m, sign
            n += 1
    return n


@inline
def _start(n, md, w):
    """w.depth[m] = how many copies of medium m hold the ray's origin (the
    deepest its running count dips below zero); w.cur the homogeneous
    media's coefficients there (with the world's)."""
    w.depth[:] = 0
    w.prefix[:] = 0
    for e in range(n):
        m = w.ev_m[e]
        w.prefix[m] += w.ev_s[e]
        if -w.prefix[m] > w.depth[m]:
            w.depth[m] = -w.prefix[m]
    w.cur[:] = 0.0
    for m in range(len(w.depth)):
        if (w.depth[m] > 0 or m == md.world) and md.grid_of[m] < 0:
            _add_medium(w.cur, md, m, 1.0)


@inline
def _add_medium(cur, md, m, k):
    """cur += k x medium m's coefficients (k: +1, -1 or a density)."""
    for c in range(3):
        cur[c] = max(cur[c] + k * md.extinction[m, c], 0.0)
        cur[3 + c] = max(cur[3 + c] + k * md.scattering[m, c], 0.0)
    lum = (0.2126 * md.scattering[m, 0] + 0.7152 * md.scattering[m, 1]
           + 0.0722 * md.scattering[m, 2])
    cur[6] = max(cur[6] + k * lum, 0.0)
    cur[7] += k * lum * md.anisotropy[m]


@inline
def _cross(md, w, e):
    """Apply crossing e to the depths and the homogeneous coefficients."""
    m, sign = w.ev_m[e], w.ev_s[e]
    before = w.depth[m] > 0
    w.depth[m] = max(w.depth[m] + sign, 0)
    after = w.depth[m] > 0
    if before != after and md.grid_of[m] < 0:
        _add_medium(w.cur, md, m, 1.0 if after else -1.0)


@inline
def _piece(md, w, ox, oy, oz, dx, dy, dz, t0, t1):
    """The end (<= t1) of the piece of the ray from t0 over which every
    medium is constant, and w.local = the coefficients over it: the
    homogeneous media's and, for each grid medium holding the ray, its
    coefficients times the density of the voxel at t0 (the piece ends at
    that voxel's far side)."""
    for c in range(8):
        w.local[c] = w.cur[c]
    end = t1
    for m in range(len(w.depth)):
        g = md.grid_of[m]
        if g < 0 or (w.depth[m] <= 0 and m != md.world):
            continue
        x = md.grid_xform[g]
        # The ray in the grid's index space (voxel centres at integers).
        px = x[0, 0] * ox + x[0, 1] * oy + x[0, 2] * oz + x[0, 3]
        py = x[1, 0] * ox + x[1, 1] * oy + x[1, 2] * oz + x[1, 3]
        pz = x[2, 0] * ox + x[2, 1] * oy + x[2, 2] * oz + x[2, 3]
        vx = x[0, 0] * dx + x[0, 1] * dy + x[0, 2] * dz
        vy = x[1, 0] * dx + x[1, 1] * dy + x[1, 2] * dz
        vz = x[2, 0] * dx + x[2, 1] * dy + x[2, 2] * dz
        # The voxel just past t0, and where the ray leaves it.
        probe = t0 + 1e-9 * (1.0 + abs(t0))
        cx, cy, cz = px + probe * vx, py + probe * vy, pz + probe * vz
        ix, iy, iz = math.floor(cx + 0.5), math.floor(cy + 0.5), math.floor(cz + 0.5)
        leave = t1
        for axis in range(3):
            v = vx if axis == 0 else (vy if axis == 1 else vz)
            p = px if axis == 0 else (py if axis == 1 else pz)
            i = ix if axis == 0 else (iy if axis == 1 else iz)
            if v > 1e-30:
                leave = min(leave, (i + 0.5 - p) / v)
            elif v < -1e-30:
                leave = min(leave, (i - 0.5 - p) / v)
        end = min(end, max(leave, probe))
        nxg, nyg, nzg = md.grid_dims[g, 0], md.grid_dims[g, 1], md.grid_dims[g, 2]
        if 0 <= ix < nxg and 0 <= iy < nyg and 0 <= iz < nzg:
            density = md.values[md.grid_offset[g] + (ix * nyg + iy) * nzg + iz]
            if density > 0.0:
                _add_medium(w.local, md, m, float(density))
    return end


@inline
def _depth(sigma, length):
    """sigma x length, 0 for sigma 0 over an infinite length."""
    return sigma * length if sigma > 0.0 else 0.0


@inline
def _has_grid(md, w):
    for m in range(len(w.depth)):
        if md.grid_of[m] >= 0 and (w.depth[m] > 0 or m == md.world):
            return True
    return False


@jit
def transmittance_loop(b, md, o, d, tmax, time, occluded, out, w):
    """out[k] (rgb) = exp(-optical depth over (0, tmax[k])) of ray k, 0
    where occluded[k] (w: scratch)."""
    for k in range(len(o)):
        if occluded[k]:
            out[k, 0] = out[k, 1] = out[k, 2] = 0.0
            continue
        ox, oy, oz, dx, dy, dz = o[k, 0], o[k, 1], o[k, 2], d[k, 0], d[k, 1], d[k, 2]
        n = _crossings(b, ox, oy, oz, dx, dy, dz, time[k], w) if len(b.handles) else 0
        _start(n, md, w)
        end = float(tmax[k])
        tau0 = tau1 = tau2 = 0.0
        t0 = 0.0
        steps = 0
        for e in range(n + 1):
            t1 = min(w.ev_t[e], end) if e < n else end
            while t0 < t1 and steps < MAX_VOXEL_STEPS:
                tb = _piece_or_whole(md, w, ox, oy, oz, dx, dy, dz, t0, t1)
                steps += 1
                length = tb - t0
                tau0 += _depth(w.local[0], length)
                tau1 += _depth(w.local[1], length)
                tau2 += _depth(w.local[2], length)
                t0 = tb
            t0 = max(t0, t1)
            if e == n or w.ev_t[e] >= end:
                break
            _cross(md, w, e)
        out[k, 0], out[k, 1], out[k, 2] = math.exp(-tau0), math.exp(-tau1), math.exp(-tau2)


@jit
def eye_media_loop(b, md, o, d, tmax, time, samples, dist, weight, phase_g, through, emitted, w):
    """Along each eye segment k over (0, tmax[k]) (inf: to infinity):
    through[k] (rgb) its transmittance, emitted[k] the media's emission it
    gathers (W/(m^2 sr)), and for the stratified uniform numbers samples[k]
    (ascending in [0, 1)) distance samples drawn in proportion to
    sigma_t e^(-tau) (sigma_t, tau: the channels' mean): dist[k, i] (inf:
    none, where the segment meets no medium), weight[k, i] (rgb) T(t)
    sigma_s(t) / (pdf(t) x samples per ray) and phase_g[k, i] the
    scattering-weighted anisotropy there (w: scratch)."""
    per_ray = samples.shape[1]
    for k in range(len(o)):
        ox, oy, oz, dx, dy, dz = o[k, 0], o[k, 1], o[k, 2], d[k, 0], d[k, 1], d[k, 2]
        n = _crossings(b, ox, oy, oz, dx, dy, dz, time[k], w) if len(b.handles) else 0
        end = tmax[k]
        # Pass 1: transmittance, emission and the mean optical depth.
        _start(n, md, w)
        w.tau[:] = 0.0
        w.gathered[:] = 0.0
        tau_mean = 0.0
        t0 = 0.0
        steps = 0
        for e in range(n + 1):
            t1 = min(w.ev_t[e], end) if e < n else end
            while t0 < t1 and steps < MAX_VOXEL_STEPS:
                tb = _piece_or_whole(md, w, ox, oy, oz, dx, dy, dz, t0, t1)
                steps += 1
                length = tb - t0
                _emission(md, w, t0, length, ox, oy, oz, dx, dy, dz)
                for c in range(3):
                    w.tau[c] += _depth(w.local[c], length)
                tau_mean += _depth((w.local[0] + w.local[1] + w.local[2]) / 3.0, length)
                t0 = tb
            t0 = max(t0, t1)
            if e == n or w.ev_t[e] >= end:
                break
            _cross(md, w, e)
        for c in range(3):
            through[k, c] = math.exp(-w.tau[c])
            emitted[k, c] = w.gathered[c]
        for i in range(per_ray):
            dist[k, i] = np.inf
        if not tau_mean > 0.0:
            continue
        # Pass 2: invert the mean optical depth at the samples' targets.
        total = -math.expm1(-tau_mean)  # 1 - e^(-tau_max), the sampled probability
        _start(n, md, w)
        i = 0
        target = -math.log1p(-samples[k, 0] * total)
        tau_mean = 0.0
        w.tau[:] = 0.0
        t0 = 0.0
        steps = 0
        for e in range(n + 1):
            t1 = min(w.ev_t[e], end) if e < n else end
            while t0 < t1 and steps < MAX_VOXEL_STEPS and i < per_ray:
                tb = _piece_or_whole(md, w, ox, oy, oz, dx, dy, dz, t0, t1)
                steps += 1
                length = tb - t0
                mean = (w.local[0] + w.local[1] + w.local[2]) / 3.0
                while i < per_ray and mean > 0.0 and tau_mean + mean * length >= target:
                    s = (target - tau_mean) / mean  # into the piece
                    pdf = mean * math.exp(-target) / total
                    for c in range(3):
                        weight[k, i, c] = (math.exp(-(w.tau[c] + w.local[c] * s)) * w.local[3 + c]
                                           / (pdf * per_ray))
                    phase_g[k, i] = w.local[7] / w.local[6] if w.local[6] > 0.0 else 0.0
                    dist[k, i] = t0 + s
                    i += 1
                    if i < per_ray:
                        target = -math.log1p(-samples[k, i] * total)
                tau_mean += _depth(mean, length)
                for c in range(3):
                    w.tau[c] += _depth(w.local[c], length)
                t0 = tb
            t0 = max(t0, t1)
            if i >= per_ray or e == n or w.ev_t[e] >= end:
                break
            _cross(md, w, e)


@inline
def _piece_or_whole(md, w, ox, oy, oz, dx, dy, dz, t0, t1):
    """_piece when a grid holds the ray, else the whole interval (w.local
    = w.cur)."""
    if _has_grid(md, w):
        return _piece(md, w, ox, oy, oz, dx, dy, dz, t0, t1)
    for c in range(8):
        w.local[c] = w.cur[c]
    return t1


@inline
def _emission(md, w, t0, length, ox, oy, oz, dx, dy, dz):
    """w.gathered += the emission of the media holding the ray over the
    piece [t0, t0 + length) times the integral of T over it (w.tau: the
    optical depth up to t0; w.local: the piece's coefficients); a grid
    medium emits in proportion to its density, or (emission_even) evenly
    where its density is above 0."""
    for c in range(3):
        w.emit[c] = 0.0
    for m in range(len(w.depth)):
        if w.depth[m] > 0 or m == md.world:
            scale = 1.0
            if md.grid_of[m] >= 0:
                scale = _density_at(md, md.grid_of[m], ox, oy, oz, dx, dy, dz,
                                    t0 + 0.5 * min(length, 1e30))
                if md.emission_even[m] and scale > 0.0:
                    scale = 1.0
            for c in range(3):
                w.emit[c] += scale * md.emission[m, c]
    for c in range(3):
        if w.emit[c] > 0.0:
            if w.local[c] > 0.0:
                part = -math.expm1(-w.local[c] * length) / w.local[c]
            else:
                part = length if length < math.inf else 0.0
            w.gathered[c] += w.emit[c] * math.exp(-w.tau[c]) * part


@inline
def _density_at(md, g, ox, oy, oz, dx, dy, dz, t):
    """The density of grid g's voxel at distance t along the ray (0 outside)."""
    x = md.grid_xform[g]
    wx, wy, wz = ox + t * dx, oy + t * dy, oz + t * dz
    ix = math.floor(x[0, 0] * wx + x[0, 1] * wy + x[0, 2] * wz + x[0, 3] + 0.5)
    iy = math.floor(x[1, 0] * wx + x[1, 1] * wy + x[1, 2] * wz + x[1, 3] + 0.5)
    iz = math.floor(x[2, 0] * wx + x[2, 1] * wy + x[2, 2] * wz + x[2, 3] + 0.5)
    nxg, nyg, nzg = md.grid_dims[g, 0], md.grid_dims[g, 1], md.grid_dims[g, 2]
    if 0 <= ix < nxg and 0 <= iy < nyg and 0 <= iz < nzg:
        return float(md.values[md.grid_offset[g] + (ix * nyg + iy) * nzg + iz])
    return 0.0


@jit
def inside_loop(b, md, p, medium, out, w):
    """out[k] = whether medium `medium` holds point p[k] (crossings of a
    ray from it along +z; w: scratch)."""
    for k in range(len(p)):
        n = _crossings(b, p[k, 0], p[k, 1], p[k, 2], 0.0, 0.0, 1.0, -1, w) if len(
            b.handles) else 0
        _start(n, md, w)
        out[k] = w.depth[medium] > 0
