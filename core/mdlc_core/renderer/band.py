"""The band shader: the pixels of one band of a prepared scene, from eye
rays to per-pixel sums (BandResult). Eye samples over each pixel's filter
footprint (and lens and shutter) become gather points; the light they
reflect is summed over gather-light pairs by the settings' method (exact,
one lightcut per gather point, or MDLC's cut per pixel), and what eye rays
see directly (light shapes, emitters, the background) is added outside
that sum.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..cuts.exact import shade_exact
from ..cuts.refine import CutResult, shade_cuts, shade_lightcuts
from ..gather.compensation import compensation_points
from ..gather.eye import (lens_samples, light_seeds, pixel_sample_positions, sample_strata,
                          time_samples, trace_eye_samples)
from ..gather.points import ShadingPoints, shading_points
from ..gather.tree import build_gather_trees
from ..lights.visible import emitted_radiance
from ..lights.world import background
from ..passes import SLOTS, slot as pass_slot
from ..scene import LUMINANCE
from ..volume.gather import volume_points
from .film import BACKGROUND_DEPTH
from .prepared import PreparedScene


def sum_by(index: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """Sums of values (K,) or (K, ...) over index (K,) in [0, n): (n,) or
    (n, ...)."""
    if values.ndim == 1:
        return np.bincount(index, weights=values, minlength=n)
    flat = values.reshape(len(values), int(np.prod(values.shape[1:])))
    return np.stack([np.bincount(index, weights=flat[:, c], minlength=n)
                     for c in range(flat.shape[1])], axis=1).reshape(n, *values.shape[1:])


def sum_by_group(index: np.ndarray, group: np.ndarray, values: np.ndarray, n: int,
                 groups: int) -> np.ndarray:
    """Sums of rgb values (K, 3) over index (K,) in [0, n) and light group
    (K,) in [0, groups) (-1: in none): (n, groups, 3)."""
    keep = group >= 0
    return sum_by(index[keep] * groups + group[keep], values[keep],
                  n * groups).reshape(n, groups, 3)


@dataclass
class BandResult:
    """Per-pixel sums over the n pixels of a band, for the passes (film.py's
    PASS_OF names each array's pass): rgb (n, 3) radiance; gathers, cut,
    rays (n, 1) gather points, cut pairs and shadow rays; bound (n, 1) the
    error bound relative to max(pixel luminance, the cut floor); coverage,
    holdout (n, 1) the filter weight of samples whose first ray hit
    something (not held out) and of held-out ones; normal, albedo (n, 3)
    first-hit normal and albedo averaged over the pixel's samples; depth (n,) of the sample
    nearest each pixel's centre; light_groups (n, G, 3) the part of rgb of
    each of the scene's G light groups (None without groups); emission,
    environment (n, 3) the part of rgb that eye rays see directly (light
    shapes and emissive surfaces; the world), not in mirrors or through
    glass; with RenderSettings.light_passes, light_passes (n,
    passes.SLOTS, 3) the part of rgb of each light pass, glossy_color and
    transmission_color (n, 3) the first hits' colours (else None). Over
    the band: max_cut, the largest cut;
    core_seconds, thread time per stage; back and hits, first hits on back
    faces and in all; eye_rays."""
    rgb: np.ndarray
    gathers: np.ndarray
    cut: np.ndarray
    rays: np.ndarray
    bound: np.ndarray
    max_cut: int
    core_seconds: dict
    coverage: np.ndarray
    holdout: np.ndarray
    normal: np.ndarray
    albedo: np.ndarray
    depth: np.ndarray
    back: int
    hits: int
    eye_rays: int
    light_groups: np.ndarray | None = None
    emission: np.ndarray | None = None
    environment: np.ndarray | None = None
    light_passes: np.ndarray | None = None
    glossy_color: np.ndarray | None = None
    transmission_color: np.ndarray | None = None


def _light_sum(p: PreparedScene, points: ShadingPoints, slot: np.ndarray, weight: np.ndarray,
               n: int, spp: int, seed: int) -> dict:
    """The sum over pairs for the band's gather points `points` (of
    pixels `slot`, filter weights `weight`); per-pixel rgb, cut pairs,
    error bound (luminance) and shadow rays, per-pixel light groups (n, G,
    3) and light passes (n, passes.SLOTS, 3) or None, and the thread
    seconds; spp and seed the pass's eye samples per pixel and seed."""
    t0 = time.perf_counter()
    method = p.settings.method if p.tree is not None else "EXACT"
    floor = p.settings.cut.floor
    k = len(p.scene.light_groups)
    passes = p.settings.light_passes
    seconds = {}
    if len(points) == 0:  # nothing lit in this band
        zero = np.zeros(n)
        return dict(rgb=np.zeros((n, 3)), cut=zero, bound=zero, rays=zero, max_cut=0,
                    groups=np.zeros((n, k, 3)) if k else None,
                    passes=np.zeros((n, SLOTS, 3)) if passes else None, seconds=seconds)
    if method == "MDLC":
        out = _mdlc(p, points, slot, weight, n, seconds, spp, seed)
    else:  # one result per gather point
        if method == "EXACT":
            res = shade_exact(points, p.light_arrays, p.tracer, k, passes, p.media)
        else:
            res = shade_lightcuts(points, weight * floor, p.light_arrays, p.light_nodes, p.tree,
                                  p.tracer, p.settings.cut, k, passes, p.media)
        out = _per_pixel(res, slot, n)
        out["max_cut"] = int(res.cut_size.max(initial=0))
    seconds["lights_sum"] = time.perf_counter() - t0
    return dict(out, seconds=seconds)


def _per_pixel(res: CutResult, index: np.ndarray, n: int) -> dict:
    """A CutResult's arrays summed over index (into [0, n)): rgb, cut,
    bound, rays, groups, passes (None where the result has none)."""
    def total(values):
        return None if values is None else sum_by(index, values.astype(np.float64), n)
    return dict(rgb=total(res.radiance), cut=total(res.cut_size), bound=total(res.error_bound),
                rays=total(res.shadow_rays), groups=total(res.light_groups),
                passes=total(res.light_passes))


def _mdlc(p: PreparedScene, points: ShadingPoints, slot: np.ndarray, weight: np.ndarray,
          n: int, seconds: dict, spp: int, seed: int) -> dict:
    """MDLC's sum for the band: one cut per pixel from the trees of light
    points that always exist, and, when some exist at one time instant
    only, one cut per pixel and instant from those instants' trees, whose
    error threshold is relative to the pixel's light (the first cut's
    estimate) rather than to the instant's own.
    Returns _per_pixel's sums and max_cut, the largest cut."""
    tree, st = p.tree, p.settings
    pixel_weight = np.bincount(slot, weights=weight, minlength=n)
    floor = pixel_weight * st.cut.floor
    always = np.where(tree.root_time < 0, p.light_nodes.new_id[tree.roots], -1)
    k = len(p.scene.light_groups)
    # A pixel with more gather points than eye samples (volume points) has
    # its pairs' bounds tightened later: pixel_pairs x sqrt(gather points /
    # eye samples) (1 for surfaces alone). Measured in fog (test_volume.py:
    # 100% of pixels within 2 x error_ratio, p99 <= 3.0%, against p99 <= 1.7%
    # and cuts 1.2-1.9x as large with pixel_pairs alone).
    pixel_pairs = st.cut.pixel_pairs * np.sqrt(np.maximum(1.0, np.bincount(slot, minlength=n) / spp))
    out = None
    for pixels in _size_classes(slot, n):
        t0 = time.perf_counter()
        if len(pixels) == n:
            sub, sub_slot = points, slot
        else:  # the pixels of one gather-tree size
            local = np.full(n, -1, np.int64)
            local[pixels] = np.arange(len(pixels))
            keep = np.nonzero(local[slot] >= 0)[0]
            sub, sub_slot = points.subset(keep), local[slot[keep]]
        gather = build_gather_trees(sub, sub_slot, len(pixels), p.normal_scale, seed)
        seconds["gather_trees"] = seconds.get("gather_trees", 0.0) + time.perf_counter() - t0
        res = shade_cuts(sub, gather, floor[pixels], p.light_arrays, p.light_nodes, p.tracer,
                         st.cut, np.broadcast_to(always, (len(pixels), len(always))),
                         pixel_pairs[pixels], k, st.light_passes, p.media)
        more = _per_pixel(res, pixels, n)
        out = more if out is None else {key: None if v is None else v + more[key]
                                        for key, v in out.items()}
    if (tree.root_time >= 0).any():
        instants = p.scene.time_instants
        key = slot.astype(np.int64) * instants + points.time
        order = np.argsort(key, kind="stable")
        groups, group = np.unique(key[order], return_inverse=True)
        sub = points.subset(order)
        t1 = time.perf_counter()
        gather = build_gather_trees(sub, group, len(groups), p.normal_scale, seed)
        seconds["gather_trees"] += time.perf_counter() - t1
        at, pixel = groups % instants, groups // instants
        roots = np.where(tree.root_time[None, :] == at[:, None],
                         p.light_nodes.new_id[tree.roots][None, :], -1)
        # Each instant's cut keeps its pairs' error relative to the pixel's
        # light (the always-existing part, shared among its instants by
        # sample weight), not to the little light of that instant alone.
        share = np.bincount(group, weights=weight[order], minlength=len(groups))
        always_lum = out["rgb"] @ LUMINANCE
        sub_floor = np.maximum(share * st.cut.floor,
                               always_lum[pixel] * share / np.maximum(pixel_weight[pixel], 1e-30))
        res = shade_cuts(sub, gather, sub_floor, p.light_arrays, p.light_nodes, p.tracer,
                         st.cut, roots, pixel_pairs[pixel], k, st.light_passes, p.media)
        more = _per_pixel(res, pixel, n)
        out = {key: None if v is None else v + more[key] for key, v in out.items()}
    out["max_cut"] = int(out["cut"].max(initial=0))
    return out


def _size_classes(slot: np.ndarray, n: int) -> list[np.ndarray]:
    """The band's pixels that have gather points, grouped by their gather
    trees' padded size (the next power of two of their gather points), so
    that pixels with many volume points do not widen every pixel's tree:
    [arange(n)] when one size serves all (within a factor of 4)."""
    counts = np.bincount(slot, minlength=n)
    size = np.ceil(np.log2(np.maximum(counts, 1))).astype(np.int64)
    lit = counts > 0
    if not lit.any() or int(size[lit].max()) - int(size[lit].min()) <= 2:
        return [np.arange(n)]
    return [np.nonzero(lit & (size == c))[0] for c in np.unique(size[lit])]


def shade_band(p: PreparedScene, px: np.ndarray, py: np.ndarray, spp: int | None = None,
               seed: int | None = None) -> BandResult:
    """Render the pixels (px, py) with spp eye samples each and the
    patterns of `seed` (default: the settings'); returns per-pixel sums for
    the passes."""
    t0 = time.perf_counter()
    spp = max(1, p.settings.eye_samples if spp is None else spp)
    seed = p.settings.seed if seed is None else seed
    x, y, slot, weight = pixel_sample_positions(px, py, spp, p.filter, seed)
    # Only a camera with depth of field samples the lens, only a scene
    # with motion the shutter.
    lens = lens_samples(px, py, spp, seed) if p.scene.camera.has_lens else None
    instants = p.scene.time_instants
    when = time_samples(px, py, spp, instants, seed) if instants > 1 else None
    segments = [] if p.media is not None else None
    s = trace_eye_samples(p.camera, p.geometry, p.materials, p.tracer,
                          x, y, slot, weight, lens, when, seed, segments)
    # Each sample of a pixel has its own light seed (the pixel's cut starts
    # from its first sample's), hashed from the pixel and the pass's seed.
    sample = np.arange(len(x)) % spp
    light_seed = sample + light_seeds(px, py, seed)[slot]
    n = len(px)
    media_emitted = np.zeros((len(x), 3))
    key = (py.astype(np.int64) * p.scene.camera.width + px)[slot] * spp + sample + seed
    if p.media is not None:  # attenuates s.throughput by the media
        volume, vol_sample, media_emitted = volume_points(
            p.media, s, segments, max(1, p.settings.volume_samples), key,
            sample_strata(px, py, spp, seed), spp, light_seed)
    t1 = time.perf_counter()
    lit = s.hit & ~s.holdout & (s.weight > 0) & (s.throughput.max(axis=1) > 0)
    points = shading_points(s, lit, light_seed[lit])
    gather_slot, gather_weight = slot[lit], s.weight[lit]
    more = False
    if p.compensation_radius > 0:
        extra, src = compensation_points(points, key[lit], p.geometry, p.materials, p.tracer,
                                         p.compensation_radius, p.settings.indirect.bounces)
        if extra is not None:
            # They weigh in the cut's floor as the eye sample they come from.
            points = ShadingPoints.concatenate(points, extra)
            gather_slot = np.concatenate([gather_slot, gather_slot[src]])
            gather_weight = np.concatenate([gather_weight, gather_weight[src]])
            more = True
    if p.media is not None and len(volume):
        points = ShadingPoints.concatenate(points, volume)
        gather_slot = np.concatenate([gather_slot, slot[vol_sample]])
        # A volume point's share of its sample's floor weight.
        gather_weight = np.concatenate([gather_weight, s.weight[vol_sample]
                                        / max(1, p.settings.volume_samples)])
        more = True
    if more:
        order = np.argsort(gather_slot, kind="stable")  # gather trees want pixel order
        points, gather_slot, gather_weight = (points.subset(order), gather_slot[order],
                                              gather_weight[order])
    lights_sum = _light_sum(p, points, gather_slot, gather_weight, n, spp, seed)
    shapes, shape_group = emitted_radiance(p.shapes, s.origin, s.direction, s.t)
    # The background seen directly (unless the film is transparent) and
    # in mirrors and through glass.
    seen = ~s.hit & (s.covered | (not p.scene.film_transparent))
    world = np.zeros_like(shapes)
    world[seen] = background(p.scene, s.direction[seen])
    scale = s.weight[:, None] * s.throughput * ~s.holdout[:, None]
    shapes, world = shapes * scale, world * scale
    emitted = s.emission * scale + s.weight[:, None] * media_emitted
    direct = shapes + emitted + world
    # The Emission and Environment passes are what the camera sees
    # directly; seen in mirrors or through glass it is light of a
    # specular bounce (passes.py).
    camera = (s.bounces == 0)[:, None]
    light_passes = None
    if p.settings.light_passes:
        chained = np.where(camera[:, 0], -1, pass_slot(s.chain.astype(np.int64), s.bounces > 1))
        light_passes = lights_sum["passes"] + sum_by_group(slot, chained, direct, n, SLOTS)
    k = len(p.scene.light_groups)
    groups = None
    if k:
        world_group = np.full(len(slot), p.scene.group_index(p.scene.world_lightgroup))
        groups = lights_sum["groups"] + sum(
            sum_by_group(slot, group, values, n, k)
            for group, values in ((shape_group, shapes), (s.emission_group, emitted),
                                  (world_group, world)))

    def per_pixel(values):
        return sum_by(slot, values, n)

    w = s.weight[:, None]
    hit = s.covered[:, None]
    # Depth is not filtered (like Cycles' single-sample Z): take the sample
    # nearest the pixel centre.
    off2 = (x - np.repeat(px + 0.5, spp)) ** 2 + (y - np.repeat(py + 0.5, spp)) ** 2
    first = np.argmin(off2.reshape(n, spp), axis=1) + np.arange(n) * spp
    rgb = lights_sum["rgb"] + per_pixel(direct)
    floor = p.settings.cut.floor
    return BandResult(
        rgb=rgb,
        gathers=np.bincount(gather_slot, minlength=n).astype(np.float64)[:, None],
        cut=lights_sum["cut"][:, None],
        rays=lights_sum["rays"][:, None],
        bound=(lights_sum["bound"] / np.maximum(rgb @ LUMINANCE, floor))[:, None],
        max_cut=lights_sum["max_cut"],
        core_seconds=dict(eye=t1 - t0, **lights_sum["seconds"]),
        coverage=per_pixel(w * (s.covered & ~s.holdout)[:, None]),
        holdout=per_pixel(w * s.holdout[:, None]),
        normal=per_pixel(w * hit * s.pass_normal),
        albedo=per_pixel(w * hit * s.pass_albedo),
        depth=np.where(s.covered[first], s.depth[first], BACKGROUND_DEPTH),
        back=int((s.backface & s.covered).sum()), hits=int(s.covered.sum()),
        eye_rays=len(x), light_groups=groups, emission=per_pixel((shapes + emitted) * camera),
        environment=per_pixel(world * camera), light_passes=light_passes,
        glossy_color=per_pixel(w * hit * s.glossy_color) if p.settings.light_passes else None,
        transmission_color=(per_pixel(w * hit * s.transmission_color)
                            if p.settings.light_passes else None))
