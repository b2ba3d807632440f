"""Gather points: the first diffuse hit of each eye-ray sample.

A pixel is discretised into `spp` eye rays drawn from its pixel filter
(mixed with uniform samples over its footprint, camera/pixel_filter.py),
stratified, weighted by the filter over the sampling density (weights sum
to one per pixel), and,
for a camera with depth of field, over the lens aperture (a second
stratified pattern, its strata paired with the pixel's at random). Rays
that hit a surface become gather points; what eye rays see directly (light
shapes, the background) is added outside the light sum. When something
moves, each sample also gets one of the scene's T time instants, stratified
per pixel the same way. Media along the rays' segments add volume gather
points (volume/gather.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bsdf.materials import MIRROR, ROUGH
from ..camera.model import CameraModel
from ..camera.pixel_filter import PixelFilter
from ..passes import GLOSSY, NO_CHAIN, TRANSMISSION
from ..sampling import rng, sobol_02
from ..shading.table import MaterialTable
from ..trace.geometry import Geometry
from ..trace.shadow import hit_terminators
from ..trace.surface import surface_hits
from ..trace.tracer import Tracer, offset_origins

MAX_SPECULAR_BOUNCES = 8  # mirror and glass bounces an eye ray follows
MAX_TRANSPARENT_BOUNCES = 8  # transparent surfaces an eye ray passes (Cycles' default)


@dataclass
class EyeSamples:
    """All eye-ray samples of a block of pixels (length N = pixels x spp).

    pixel: index of the sample's pixel within the band.
    weight: S_j, the sample's normalised filter weight (sums to 1 per pixel).
    time: the sample's time instant (0 for a still scene).
    hit: bool; for hits: position, normal (shading, facing the eye),
    geometric_normal (facing the eye), albedo (the diffuse lobe's
    reflectance), specular_f0, specular_white, alpha (the specular lobe's
    weights and GGX roughness, bsdf.materials.SurfaceLobes), emission (radiance the
    surface emits towards the eye) and emission_group (its light group, -1:
    none), depth (view-axis distance), holdout (bool),
    terminator and terminator_cutoff (the shadow-terminator offset of the
    hit, trace.shadow.terminator_offsets, and its object's cutoff, 0: off).
    Rays that met mirrors or glass continue: origin, direction, t, hit and
    the hit attributes are of the last segment, throughput (N, 3) the
    reflectances met on the way, bounces (N,) how many mirrors and glass
    surfaces they met and chain (N,) the kind of the first of them
    (passes.GLOSSY: a mirror or glass reflecting, passes.TRANSMISSION:
    glass refracting, passes.NO_CHAIN: none); covered (the first ray hit
    something), pass_normal, pass_albedo, glossy_color,
    transmission_color (the first hit's colour passes), depth and holdout
    are of the first hit.
    """
    pixel: np.ndarray
    weight: np.ndarray
    time: np.ndarray
    hit: np.ndarray
    covered: np.ndarray
    origin: np.ndarray
    direction: np.ndarray
    t: np.ndarray
    throughput: np.ndarray
    position: np.ndarray
    normal: np.ndarray
    geometric_normal: np.ndarray
    albedo: np.ndarray
    specular_f0: np.ndarray
    specular_white: np.ndarray
    alpha: np.ndarray
    emission: np.ndarray
    emission_group: np.ndarray
    depth: np.ndarray
    holdout: np.ndarray
    backface: np.ndarray
    pass_normal: np.ndarray
    pass_albedo: np.ndarray
    terminator: np.ndarray
    terminator_cutoff: np.ndarray
    bounces: np.ndarray
    chain: np.ndarray
    glossy_color: np.ndarray
    transmission_color: np.ndarray


def _mix(h: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser on uint64 values."""
    for shift, mult in ((30, 0xBF58476D1CE4E5B9), (27, 0x94D049BB133111EB)):
        h = (h ^ (h >> np.uint64(shift))) * np.uint64(mult)
    return h ^ (h >> np.uint64(31))


def hashed_uniforms(key: np.ndarray, count: int, salt: int) -> np.ndarray:
    """(n, count) uniform numbers in [0, 1) from 64-bit keys (n,) (one per
    eye sample, the same in every band and process) and a salt."""
    k = np.arange(count, dtype=np.uint64)[None, :]
    h = _mix(_mix(key.astype(np.uint64) ^ np.uint64(salt & 0xFFFFFFFF))[:, None]
             ^ (k * np.uint64(0x9E3779B97F4A7C15)))
    return (h >> np.uint64(11)).astype(np.float64) * (1.0 / 2.0 ** 53)


def _pixel_hash(px: np.ndarray, py: np.ndarray, salt: int) -> np.ndarray:
    """A 64-bit hash (n,) of integer pixel coordinates and a salt (the same
    in every band and process)."""
    return _mix((px.astype(np.uint64) * np.uint64(0x9E3779B97F4A7C15))
                ^ (py.astype(np.uint64) * np.uint64(0xC2B2AE3D27D4EB4F))
                ^ np.uint64(salt & 0xFFFFFFFF))


def light_seeds(px: np.ndarray, py: np.ndarray, seed: int) -> np.ndarray:
    """(n,) int64 >= 0: the light seed of each pixel's first eye sample
    (sample k takes it + k; cuts/refine.py draws light representatives
    from it), hashed from the pixel and the pass's seed: neighbouring
    pixels, and the passes a viewport or an edge pass adds up, draw
    independent representatives, whose errors average out."""
    return (_pixel_hash(px, py, 0x5E75 + 7919 * seed) >> np.uint64(11)).astype(np.int64)


def _scrambled_pattern(px: np.ndarray, py: np.ndarray, spp: int, seed: int,
                       salt: int) -> np.ndarray:
    """The first spp points of a (0, 2)-sequence in every pixel, decorrelated
    by random digit scrambling from a hash of the pixel: (n, spp, 2) in
    [0, 1). Each axis alone is stratified into spp strips (spp a power of
    two; nearly so otherwise), which a separable filter's sampling needs:
    a jittered grid has only sqrt(spp) strips per axis, too few to reach
    the filter's tails."""
    sx, sy = sobol_02(spp)
    h = _pixel_hash(px, py, seed * 1000003 + salt)
    mx, my = h & np.uint64(0xFFFFFFFF), h >> np.uint64(32)
    scale = 1.0 / 2.0 ** 32
    return np.stack([(sx[None, :] ^ mx[:, None]).astype(np.float64) * scale,
                     (sy[None, :] ^ my[:, None]).astype(np.float64) * scale], -1)


def _unpaired_pattern(px, py, spp: int, seed: int, salt: int, order_seed: int) -> np.ndarray:
    """_scrambled_pattern with its strata in a fixed random order (drawn from
    order_seed), so the samples of another dimension are not paired with the
    pixel-area strata."""
    order = rng(order_seed).permutation(spp)
    return _scrambled_pattern(px, py, spp, seed, salt)[:, order]


def lens_samples(px: np.ndarray, py: np.ndarray, spp: int, seed: int) -> np.ndarray:
    """Uniform lens coordinates (n spp, 2) in [0, 1)^2 for the samples of
    pixel_sample_positions: stratified per pixel, unpaired with the pixel
    area."""
    return _unpaired_pattern(px, py, spp, seed, 1, seed + 17).reshape(-1, 2)


def _pixel_permutations(px: np.ndarray, py: np.ndarray, spp: int, salt: int) -> np.ndarray:
    """(n, spp) a random permutation of range(spp) per pixel, from a hash of
    the pixel, the sample and salt (the same in every band and process)."""
    k = np.arange(spp, dtype=np.uint64)[None, :]
    h = _mix(_pixel_hash(px, py, salt)[:, None] ^ (k * np.uint64(0x165667B19E3779F9)))
    return np.argsort(h, axis=1, kind="stable")


def sample_strata(px: np.ndarray, py: np.ndarray, spp: int, seed: int) -> np.ndarray:
    """(n spp,) a stratum in [0, spp) per sample of pixel_sample_positions,
    a random permutation per pixel: for a dimension sampled jointly over
    the pixel's samples (the distances along their rays, volume/gather.py)."""
    return _pixel_permutations(px, py, spp, seed + 43).reshape(-1)


def time_samples(px: np.ndarray, py: np.ndarray, spp: int, instants: int,
                 seed: int) -> np.ndarray:
    """Time instants (n spp,) in [0, instants) for the samples of
    pixel_sample_positions: stratified per pixel (each instant equally often
    when spp is a multiple), the strata in a random order per pixel. (One
    order for every pixel pairs each instant with the same sub-pixel
    positions everywhere: a moving edge then shows a pattern repeating
    from pixel to pixel.)"""
    u = _scrambled_pattern(px, py, spp, seed, 2)[..., 0]
    strata = (_pixel_permutations(px, py, spp, seed + 29) + u) / spp
    return np.minimum((strata * instants).astype(np.int32), instants - 1).reshape(-1)


def pixel_sample_positions(px: np.ndarray, py: np.ndarray, spp: int, filt: PixelFilter,
                           seed: int):
    """Raster positions of `spp` samples per pixel drawn from its filter's
    sampling density (PixelFilter.sample; px, py: integer raster pixel
    coordinates), stratified. Returns (x, y, slot, weight): slot is the
    index into px of the sample's pixel (samples of a pixel are adjacent),
    weight S_j the filter over the density, normalised to sum to 1 per
    pixel."""
    n = len(px)
    uu = _scrambled_pattern(px, py, spp, seed, 0)
    ox, oy = filt.sample(uu[..., 0].ravel()), filt.sample(uu[..., 1].ravel())
    w = (filt.sample_weight(ox) * filt.sample_weight(oy)).reshape(n, spp)
    w = (w / np.maximum(w.sum(axis=1, keepdims=True), 1e-30)).ravel()
    x = np.repeat(px.astype(np.float64) + 0.5, spp) + ox
    y = np.repeat(py.astype(np.float64) + 0.5, spp) + oy
    return x, y, np.repeat(np.arange(n), spp), w


def trace_eye_samples(camera: CameraModel, geometry: Geometry, materials: MaterialTable,
                      tracer: Tracer, x: np.ndarray, y: np.ndarray, pixel: np.ndarray,
                      weight: np.ndarray, lens: np.ndarray | None = None,
                      time: np.ndarray | None = None, seed: int = 0,
                      segments: list | None = None) -> EyeSamples:
    """Trace eye rays through raster positions (and lens samples, for a
    camera with depth of field; at time instants, when something moves),
    follow them through mirrors and clear glass, and shade the hits they
    end on. The passes' depth, normal and albedo are of the first hit.
    segments: a list to which each traced segment is appended, for the
    media along them: (rows (K,) sample indices, origin, direction (K, 3),
    end (K,) metres (the hit, or the ray's limit), throughput (K, 3) the
    reflectances met before it)."""
    o, d, tmax = camera.generate_rays(x, y, lens, time)
    tri, t, u, v = tracer.intersect(o, d, tmax, time)
    hit = tri >= 0
    n = len(x)
    if segments is not None:
        segments.append((np.arange(n), o, d, np.where(hit, t, tmax), np.ones((n, 3))))
    f = _Hits(n)
    rows = np.nonzero(hit)[0]
    f.shade(geometry, materials, rows, o[rows], d[rows], tri[rows], t[rows], u[rows], v[rows])
    depth = np.full(n, np.inf)
    holdout = np.zeros(n, bool)
    backface = np.zeros(n, bool)
    if hit.any():
        depth[hit] = camera.depth(f.position[hit], None if time is None else time[hit])
        holdout[hit] = geometry.holdout_mask[tri[hit]]
        backface[hit] = f.back[hit]
    first_normal, first_albedo, covered = f.normal.copy(), f.albedo.copy(), hit.copy()
    chain = _Chain(n, f.gloss)
    throughput = np.ones((n, 3))
    if materials.has_transparency:
        o, d, t, hit = _pass_transparent(geometry, materials, tracer, f, o, d, t, hit,
                                         throughput, time, seed, segments)
    if materials.has_specular:
        o, d, t, hit = _follow_specular(geometry, materials, tracer, f, o, d, t, hit,
                                        throughput, chain, time, seed, segments)
    return EyeSamples(pixel=pixel, weight=np.asarray(weight, np.float64),
                      time=np.zeros(n, np.int32) if time is None else time, hit=hit,
                      covered=covered, origin=o, direction=d, t=np.where(hit, t, np.inf), throughput=throughput,
                      position=f.position, normal=f.normal, geometric_normal=f.gnormal,
                      albedo=f.albedo, specular_f0=f.f0, specular_white=f.white, alpha=f.alpha,
                      emission=f.emission, emission_group=f.emission_group, depth=depth, holdout=holdout, backface=backface,
                      pass_normal=first_normal, pass_albedo=first_albedo,
                      terminator=f.terminator, terminator_cutoff=f.cutoff,
                      bounces=chain.bounces, chain=chain.kind, glossy_color=chain.glossy,
                      transmission_color=chain.transmission)


class _Chain:
    """Per ray, the specular bounces followed (EyeSamples.bounces, chain)
    and the first hit's glossy and transmission colours (N, 3), starting
    from those of a rough first hit (`glossy`)."""

    def __init__(self, n: int, glossy: np.ndarray):
        self.bounces = np.zeros(n, np.int32)
        self.kind = np.full(n, NO_CHAIN, np.int8)
        self.glossy = glossy.copy()
        self.transmission = np.zeros((n, 3))

    def bounce(self, rows, kind, glossy, transmission):
        """Rows met a specular surface, of pass kind `kind` (per row); at
        the first hit, its colours are glossy and transmission (per row)."""
        first = self.bounces[rows] == 0
        r = rows[first]
        self.kind[r] = kind[first]
        self.glossy[r] = glossy[first]
        self.transmission[r] = transmission[first]
        self.bounces[rows] += 1


class _Hits:
    """Per-ray surface attributes, filled for the rays that hit."""

    def __init__(self, n: int):
        self.position = np.zeros((n, 3))
        self.normal = np.zeros((n, 3))
        self.gnormal = np.zeros((n, 3))
        self.albedo = np.zeros((n, 3))
        self.gloss = np.zeros((n, 3))
        self.base = np.zeros((n, 3))
        self.f0 = np.zeros((n, 3))
        self.white = np.zeros(n)
        self.alpha = np.ones(n)
        self.emission = np.zeros((n, 3))
        self.transparency = np.zeros((n, 3))
        self.emission_group = np.full(n, -1, np.int32)
        self.material = np.full(n, -1, np.int64)
        self.back = np.zeros(n, bool)
        self.terminator = np.zeros((n, 3))
        self.cutoff = np.zeros(n)

    def shade(self, geometry, materials, rows, o, d, tri, t, u, v):
        """Fill `rows` (ray indices) from their hits: o, d, tri (all >= 0),
        t, u, v given for those rows."""
        if len(rows) == 0:
            return
        sh = surface_hits(geometry, o, d, tri, t, u, v)
        shading = materials.shade(sh, geometry)
        lobes = shading.lobes
        self.position[rows], self.normal[rows], self.gnormal[rows] = (
            sh.position, shading.normal, sh.geometric_normal)
        self.albedo[rows], self.f0[rows], self.white[rows], self.alpha[rows] = (
            lobes.diffuse, lobes.f0, lobes.white, lobes.alpha)
        self.gloss[rows] = lobes.glossy_color
        self.base[rows] = shading.base
        self.emission[rows] = shading.emission
        self.transparency[rows] = shading.transparency
        self.emission_group[rows] = geometry.tri_group[tri]
        self.material[rows] = sh.material
        self.back[rows] = sh.back
        self.terminator[rows], self.cutoff[rows] = hit_terminators(geometry, tri, u, v,
                                                                   sh.geometric_normal)


def _pass_transparent(geometry, materials, tracer, f: _Hits, o, d, t, hit, throughput, time,
                      seed, segments):
    """Continue rays through transparent surfaces (Transparent BSDF,
    Principled Alpha), at most MAX_TRANSPARENT_BOUNCES times: a ray at a
    surface of transparency T (RGB) goes on with probability p = mean(T),
    its throughput times T / p, else it stays with the surface's closures
    divided by 1 - p (unbiased; alpha-clipped surfaces, T 0 or 1, make no
    noise). Updates f and throughput in place; returns the rays' last
    (origin, direction, t, hit)."""
    o, d, t, hit = o.copy(), d.copy(), t.copy(), hit.copy()
    gen = rng(seed + 7717)
    for _ in range(MAX_TRANSPARENT_BOUNCES):
        p = np.where(hit, np.clip(f.transparency.mean(axis=1), 0.0, 1.0), 0.0)
        rows = np.nonzero(p > 0)[0]
        if len(rows) == 0:
            break
        go = gen.random(len(rows)) < p[rows]
        stay, rows = rows[~go], rows[go]
        _keep_surface(f, stay, p[stay])
        f.transparency[stay] = 0.0
        if len(rows) == 0:
            break
        throughput[rows] *= f.transparency[rows] / p[rows][:, None]
        _continue(geometry, materials, tracer, f, rows, d[rows], o, d, t, hit, throughput,
                  time, segments)
    left = np.nonzero(hit & (f.transparency.max(axis=1) > 0))[0]
    _keep_surface(f, left, np.minimum(np.clip(f.transparency[left].mean(axis=1), 0, 1),
                                      1.0 - 1e-6))
    return o, d, t, hit


def _keep_surface(f: _Hits, rows, p) -> None:
    """Rays `rows` stay on their surface, which they pass with probability
    p (per row): its closures divided by 1 - p."""
    keep = 1.0 / (1.0 - p)
    for a in (f.albedo, f.f0, f.gloss, f.emission):
        a[rows] *= keep[:, None]
    f.white[rows] *= keep


def _continue(geometry, materials, tracer, f: _Hits, rows, new_d, o, d, t, hit, throughput,
              time, segments) -> None:
    """Rays `rows` leave their surface along new_d: trace them, record the
    segment, and shade what they hit in place of the surface (o, d, t,
    hit and f updated in place)."""
    o[rows] = offset_origins(f.position[rows], f.gnormal[rows], new_d)
    d[rows] = new_d
    when = None if time is None else time[rows]
    tri2, t2, u2, v2 = tracer.intersect(o[rows], d[rows], np.full(len(rows), np.inf), when)
    hit[rows] = tri2 >= 0
    t[rows] = t2
    if segments is not None:
        segments.append((rows, o[rows], d[rows], np.where(tri2 >= 0, t2, np.inf),
                         throughput[rows].copy()))
    for a in (f.albedo, f.f0, f.emission, f.transparency):
        a[rows] = 0.0
    f.white[rows] = 0.0
    f.emission_group[rows] = -1
    f.material[rows] = -1
    ok = tri2 >= 0
    r2 = rows[ok]
    f.shade(geometry, materials, r2, o[r2], d[r2], tri2[ok], t2[ok], u2[ok], v2[ok])


def _follow_specular(geometry, materials, tracer, f: _Hits, o, d, t, hit, throughput,
                     chain: _Chain, time, seed, segments):
    """Continue the rays that hit a mirror (Schlick's Fresnel with the base
    colour as F0) or clear glass (dielectric Fresnel: reflected with its
    probability, else refracted and tinted by the base colour), at most
    MAX_SPECULAR_BOUNCES times; rays still on a specular surface then end
    black. The colour passes of a first specular hit are what it reflects
    (glossy) and refracts (transmission) on average. Updates f, throughput
    (N, 3) and chain in place; returns the rays' last (origin, direction,
    t, hit)."""
    o, d, t, hit = o.copy(), d.copy(), t.copy(), hit.copy()
    gen = rng(seed + 4099)
    def specular_rows():
        kind = np.where(hit, materials.specular_kind(f.material), ROUGH)
        return np.nonzero(kind != ROUGH)[0], kind

    for _ in range(MAX_SPECULAR_BOUNCES):
        rows, kind = specular_rows()
        if len(rows) == 0:
            break
        n, di = f.normal[rows], d[rows]
        cos_i = np.clip(-np.einsum("ij,ij->i", n, di), 0.0, 1.0)
        mirror = di + 2.0 * cos_i[:, None] * n
        new_d = mirror
        factor = np.ones((len(rows), 3))
        pass_kind = np.full(len(rows), GLOSSY, np.int8)
        glossy_color, transmission_color = np.zeros((len(rows), 3)), np.zeros((len(rows), 3))
        metal = kind[rows] == MIRROR
        if metal.any():
            f0 = f.base[rows[metal]]
            factor[metal] = f0 + (1.0 - f0) * ((1.0 - cos_i[metal]) ** 5)[:, None]
            glossy_color[metal] = factor[metal]
        glass = ~metal
        if glass.any():
            ior = materials.ior[np.maximum(f.material[rows[glass]], 0)]
            eta = np.where(f.back[rows[glass]], 1.0 / ior, ior)  # n_t / n_i
            ci = cos_i[glass]
            sin2_t = (1.0 - ci * ci) / (eta * eta)
            ct = np.sqrt(np.maximum(1.0 - sin2_t, 0.0))
            rs = ((ci - eta * ct) / np.maximum(ci + eta * ct, 1e-30)) ** 2
            rp = ((ct - eta * ci) / np.maximum(ct + eta * ci, 1e-30)) ** 2
            fresnel = np.where(sin2_t >= 1.0, 1.0, 0.5 * (rs + rp))
            refract = gen.random(len(ci)) >= fresnel
            through = di[glass] / eta[:, None] + (ci / eta - ct)[:, None] * n[glass]
            g_dir = np.where(refract[:, None], through, mirror[glass])
            new_d[glass] = g_dir / np.linalg.norm(g_dir, axis=1, keepdims=True)
            factor[glass] = np.where(refract[:, None], f.base[rows[glass]], 1.0)
            pass_kind[glass] = np.where(refract, TRANSMISSION, GLOSSY)
            glossy_color[glass] = fresnel[:, None]
            transmission_color[glass] = (1.0 - fresnel)[:, None] * f.base[rows[glass]]
        chain.bounce(rows, pass_kind, glossy_color, transmission_color)
        throughput[rows] *= factor
        _continue(geometry, materials, tracer, f, rows, new_d, o, d, t, hit, throughput, time,
                  segments)
    throughput[specular_rows()[0]] = 0.0  # still bouncing: ends black
    return o, d, t, hit
