"""The walk of a ray through the media's boundaries, compiled (numba).

A ray's media are found from the boundary triangles it crosses over (0,
inf), not only up to its end, so that a ray starting or ending inside a
medium knows it: crossing a boundary against its outward normal enters
the medium, along it leaves; a medium whose first crossing on the ray is
a leaving one held the origin (nested copies count up). Between
crossings the coefficients are constant (homogeneous media), so optical
depth, transmittance and emission along a segment are sums of
per-interval terms, and a distance sample inverts a piecewise linear
optical depth.

Boundary scenes are Embree scenes of the placements that bound media
(tracer.Tracer.boundaries): handles (S,), the time instant each serves
(-1: always), and per instance the first Geometry row of its triangles
(starts[offset[s] + instID] + primID is the row hit).
"""
from __future__ import annotations

import math

import numpy as np

from ..jit import inline, jit
from ..trace.embree import INVALID, _call, scratch

MAX_CROSSINGS = 128  # boundary crossings a ray records (more are ignored)


def scratch(media: int) -> tuple:
    """Work arrays of the loops for one thread: crossing distances, media
    and signs, per-medium depths and counts, the current coefficients."""
    return (np.zeros(MAX_CROSSINGS + 1), np.zeros(MAX_CROSSINGS + 1, np.int64),
            np.zeros(MAX_CROSSINGS + 1, np.int64), np.zeros(media, np.int64),
            np.zeros(media, np.int64), np.zeros(8))


@inline
def _crossings(fn, handles, scene_time, offset, starts, vertices, triangles, row_medium,
               ox, oy, oz, dx, dy, dz, when, f, u, record, ev_t, ev_m, ev_s):
    """The boundary crossings of one ray over (0, inf), sorted by distance:
    ev_t (t, m), ev_m (medium), ev_s (+1 entering, -1 leaving); returns
    their number."""
    n = 0
    for s in range(len(handles)):
        if scene_time[s] >= 0 and scene_time[s] != when:
            continue
        tnear = 0.0
        for _ in range(4 * MAX_CROSSINGS):
            f[0], f[1], f[2], f[3] = ox, oy, oz, tnear
            f[4], f[5], f[6], f[7] = dx, dy, dz, 0.0
            f[8] = 3.0e38
            u[9], u[10], u[11] = INVALID, 0, 0
            u[17], u[18], u[19] = INVALID, INVALID, INVALID
            _call(fn, handles[s], record)
            if u[18] == INVALID:
                break
            t = float(f[8])
            row = starts[offset[s] + u[19]] + u[17]
            tnear = t * (1.0 + 1e-6) + 1e-6
            m = row_medium[row]
            if m < 0 or n >= MAX_CROSSINGS:
                continue
            a, b, c = triangles[row, 0], triangles[row, 1], triangles[row, 2]
            e1x, e1y, e1z = (vertices[b, 0] - vertices[a, 0], vertices[b, 1] - vertices[a, 1],
                             vertices[b, 2] - vertices[a, 2])
            e2x, e2y, e2z = (vertices[c, 0] - vertices[a, 0], vertices[c, 1] - vertices[a, 1],
                             vertices[c, 2] - vertices[a, 2])
            nx, ny, nz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
            sign = 1 if nx * dx + ny * dy + nz * dz < 0.0 else -1
            i = n  # insertion into the sorted list
            while i > 0 and ev_t[i - 1] > t:
                ev_t[i], ev_m[i], ev_s[i] = ev_t[i - 1], ev_m[i - 1], ev_s[i - 1]
                i -= 1
            ev_t[i], ev_m[i], ev_s[i] = t, m, sign
            n += 1
    return n


@inline
def _start_depths(n, ev_m, ev_s, depth, prefix):
    """depth[m] = how many copies of medium m hold the ray's origin (the
    deepest its running count dips below zero); prefix: scratch."""
    depth[:] = 0
    prefix[:] = 0
    for e in range(n):
        m = ev_m[e]
        prefix[m] += ev_s[e]
        if -prefix[m] > depth[m]:
            depth[m] = -prefix[m]


@inline
def _enter(depth, m, sign, extinction, scattering, anisotropy, cur):
    """Update depth[m] by sign and the coefficients in `cur` (sigma_t rgb,
    sigma_s rgb, sum of sigma_s luminance, sum of its product with g) when
    the medium starts or stops holding the ray."""
    before = depth[m] > 0
    depth[m] = max(depth[m] + sign, 0)
    after = depth[m] > 0
    if before != after:
        k = 1.0 if after else -1.0
        for c in range(3):
            cur[c] = max(cur[c] + k * extinction[m, c], 0.0)
            cur[3 + c] = max(cur[3 + c] + k * scattering[m, c], 0.0)
        lum = 0.2126 * scattering[m, 0] + 0.7152 * scattering[m, 1] + 0.0722 * scattering[m, 2]
        cur[6] = max(cur[6] + k * lum, 0.0)
        cur[7] += k * lum * anisotropy[m]


@inline
def _reset(cur, depth, extinction, scattering, anisotropy, world):
    """cur for the media in depth plus the world medium."""
    cur[:] = 0.0
    for m in range(len(depth)):
        if depth[m] > 0 or m == world:
            for c in range(3):
                cur[c] += extinction[m, c]
                cur[3 + c] += scattering[m, c]
            lum = 0.2126 * scattering[m, 0] + 0.7152 * scattering[m, 1] + 0.0722 * scattering[m, 2]
            cur[6] += lum
            cur[7] += lum * anisotropy[m]


@jit
def transmittance_loop(fn, handles, scene_time, offset, starts, vertices, triangles, row_medium,
                       extinction, scattering, anisotropy, world, o, d, tmax, time, occluded,
                       out, f, u, record, ev_t, ev_m, ev_s, depth, prefix, cur):
    """out[k] (rgb) = exp(-optical depth over (0, tmax[k])) of ray k, 0
    where occluded[k]. The last six arrays are scratch (`scratch`)."""
    for k in range(len(o)):
        if occluded[k]:
            out[k, 0] = out[k, 1] = out[k, 2] = 0.0
            continue
        n = 0
        if len(handles):
            n = _crossings(fn, handles, scene_time, offset, starts, vertices, triangles,
                           row_medium, o[k, 0], o[k, 1], o[k, 2], d[k, 0], d[k, 1], d[k, 2],
                           time[k], f, u, record, ev_t, ev_m, ev_s)
        _start_depths(n, ev_m, ev_s, depth, prefix)
        _reset(cur, depth, extinction, scattering, anisotropy, world)
        end = float(tmax[k])
        tau0 = tau1 = tau2 = 0.0
        t0 = 0.0
        for e in range(n + 1):
            t1 = min(ev_t[e], end) if e < n else end
            length = t1 - t0
            if length > 0.0:
                tau0 += _depth(cur[0], length)
                tau1 += _depth(cur[1], length)
                tau2 += _depth(cur[2], length)
            t0 = max(t0, t1)
            if e == n or ev_t[e] >= end:
                break
            _enter(depth, ev_m[e], ev_s[e], extinction, scattering, anisotropy, cur)
        out[k, 0], out[k, 1], out[k, 2] = math.exp(-tau0), math.exp(-tau1), math.exp(-tau2)


@jit
def eye_media_loop(fn, handles, scene_time, offset, starts, vertices, triangles, row_medium,
                   extinction, scattering, anisotropy, emission, world, o, d, tmax, time,
                   samples, dist, weight, phase_g, through, emitted, f, u, record, ev_t, ev_m,
                   ev_s, depth, prefix, cur, emit, tau, gathered):
    """Along each eye segment k over (0, tmax[k]) (inf: to infinity):
    through[k] (rgb) its transmittance, emitted[k] the media's emission it
    gathers (W/(m^2 sr)), and for the stratified uniform numbers samples[k]
    (ascending in [0, 1)) distance samples drawn in proportion to
    sigma_t e^(-tau) (sigma_t, tau: the channels' mean): dist[k, i] (inf:
    none, where the segment meets no medium), weight[k, i] (rgb) T(t)
    sigma_s(t) / (pdf(t) x samples per ray) and phase_g[k, i] the
    scattering-weighted anisotropy there. The last nine arrays are
    scratch (`scratch`, then three of 3)."""
    per_ray = samples.shape[1]
    for k in range(len(o)):
        n = 0
        if len(handles):
            n = _crossings(fn, handles, scene_time, offset, starts, vertices, triangles,
                           row_medium, o[k, 0], o[k, 1], o[k, 2], d[k, 0], d[k, 1], d[k, 2],
                           time[k], f, u, record, ev_t, ev_m, ev_s)
        end = tmax[k]
        # Pass 1: transmittance, emission and the mean optical depth.
        _start_depths(n, ev_m, ev_s, depth, prefix)
        _reset(cur, depth, extinction, scattering, anisotropy, world)
        tau[:] = 0.0
        gathered[:] = 0.0
        tau_mean = 0.0
        t0 = 0.0
        for e in range(n + 1):
            t1 = min(ev_t[e], end) if e < n else end
            length = t1 - t0
            if length > 0.0:
                _emission(depth, emission, world, emit)
                for c in range(3):
                    if emit[c] > 0.0:  # emission x the integral of T over the interval
                        if cur[c] > 0.0:
                            part = -math.expm1(-cur[c] * length) / cur[c]
                        else:
                            part = length if length < math.inf else 0.0
                        gathered[c] += emit[c] * math.exp(-tau[c]) * part
                    tau[c] += _depth(cur[c], length)
                tau_mean += _depth((cur[0] + cur[1] + cur[2]) / 3.0, length)
            t0 = max(t0, t1)
            if e == n or ev_t[e] >= end:
                break
            _enter(depth, ev_m[e], ev_s[e], extinction, scattering, anisotropy, cur)
        for c in range(3):
            through[k, c] = math.exp(-tau[c])
            emitted[k, c] = gathered[c]
        for i in range(per_ray):
            dist[k, i] = np.inf
        if not tau_mean > 0.0:
            continue
        # Pass 2: invert the mean optical depth at the samples' targets.
        total = -math.expm1(-tau_mean)  # 1 - e^(-tau_max), the sampled probability
        _start_depths(n, ev_m, ev_s, depth, prefix)
        _reset(cur, depth, extinction, scattering, anisotropy, world)
        i = 0
        target = -math.log1p(-samples[k, 0] * total)
        tau_mean = 0.0
        tau[:] = 0.0
        t0 = 0.0
        for e in range(n + 1):
            t1 = min(ev_t[e], end) if e < n else end
            length = t1 - t0
            mean = (cur[0] + cur[1] + cur[2]) / 3.0
            while i < per_ray and mean > 0.0 and tau_mean + mean * length >= target:
                s = (target - tau_mean) / mean  # into the interval
                t = t0 + s
                pdf = mean * math.exp(-target) / total
                for c in range(3):
                    weight[k, i, c] = (math.exp(-(tau[c] + cur[c] * s)) * cur[3 + c]
                                       / (pdf * per_ray))
                phase_g[k, i] = cur[7] / cur[6] if cur[6] > 0.0 else 0.0
                dist[k, i] = t
                i += 1
                if i < per_ray:
                    target = -math.log1p(-samples[k, i] * total)
            if length > 0.0:
                tau_mean += _depth(mean, length)
                for c in range(3):
                    tau[c] += _depth(cur[c], length)
            t0 = max(t0, t1)
            if i >= per_ray or e == n or ev_t[e] >= end:
                break
            _enter(depth, ev_m[e], ev_s[e], extinction, scattering, anisotropy, cur)


@inline
def _depth(sigma, length):
    """sigma x length, 0 for sigma 0 over an infinite length."""
    return sigma * length if sigma > 0.0 else 0.0


@inline
def _emission(depth, emission, world, out):
    """out (rgb) = the emission of the media holding the ray."""
    out[:] = 0.0
    for m in range(len(depth)):
        if depth[m] > 0 or m == world:
            for c in range(3):
                out[c] += emission[m, c]
