"""Top-level renderer: a Scene in, pass images out.

The region is rendered in bands of rows; bands run in parallel on the
thread pool (Embree and the numpy kernels release the GIL), and the caller's
`on_band` callback runs on the calling thread between bands (Blender API
calls are only safe there).

Pass images are (H, W, C) float32 with row 0 at the bottom, scene-linear.
"""
from __future__ import annotations

import time
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import dataclass, field

import numpy as np

from . import parallel
from .camera import CameraModel
from .emitters import emitted_radiance
from .bounds import NodeBounds
from .exact import shade_exact
from .light_tree import build_light_tree
from .gather_tree import build_gather_trees
from .product_cut import CutSettings, shade_cuts, shade_lightcuts
from .gather import (EyeSamples, lens_samples, pixel_sample_positions, time_samples,
                     trace_eye_samples)
from .geometry import build_geometry
from .emissive import emissive_light_points
from .lights import LightPoints, LightSampling, discretise_lights
from .vpl import VPLSettings, trace_vpls
from .world import background, world_light_points
from .materials import MaterialTable
from .pixel_filter import PixelFilter
from .scene import LUMINANCE, Scene
from .shading import ShadingPoints
from .tracer import Tracer

BACKGROUND_DEPTH = 1.0e10  # Blender's Depth for rays that hit nothing


def shading_points(s: EyeSamples, lit: np.ndarray, rep_set: np.ndarray) -> ShadingPoints:
    """The eye samples `lit` as gather points: lobe weights times the filter
    weight S_j; three lobes only when some point is glossy."""
    weight = s.weight[lit, None] * s.throughput[lit]  # S_j x what mirrors and glass pass
    diffuse = weight * s.albedo[lit] / np.pi
    if (s.specular_white[lit] > 0).any():
        white = weight * s.specular_white[lit, None]
        coefficient = np.stack([diffuse, weight * s.specular_f0[lit], white], axis=1)
    else:
        coefficient = diffuse[:, None, :]
    # Cycles offsets shadow rays of smooth-shaded triangles only: flat ones
    # (zero offset) keep the plain origin.
    offset = s.terminator[lit]
    cutoff = np.where(offset.any(axis=1), s.terminator_cutoff[lit], 0.0)
    smooth = bool((cutoff > 0).any())
    return ShadingPoints(s.position[lit], s.normal[lit], s.geometric_normal[lit],
                         -s.direction[lit], s.alpha[lit], coefficient, rep_set, s.time[lit],
                         offset if smooth else None, cutoff if smooth else None)


def sum_by(index: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """Sums of values (K,) or (K, C) over index (K,) in [0, n): (n,) or (n, C)."""
    if values.ndim == 1:
        return np.bincount(index, weights=values, minlength=n)
    return np.stack([np.bincount(index, weights=values[:, c], minlength=n)
                     for c in range(values.shape[1])], axis=1)


class Cancelled(Exception):
    """The caller asked the render to stop."""


@dataclass
class RenderSettings:
    """method: "MDLC" (one cut per pixel through the product of its gather
    tree and the light tree), "LIGHTCUTS" (a cut through the light tree per
    gather point) or "EXACT" (every pair, the reference); exact_below: with
    at most this many light points MDLC and LIGHTCUTS sum exactly; cut: the
    cuts' error ratio, floor and size limit; indirect: the VPLs that carry
    indirect light (none by default); tree_builder: "agglomerative" or
    "morton"; eye_samples: eye rays per pixel; filter_type/filter_width:
    Blender's pixel filter (width in pixels); region: (x0, y0, x1, y1) raster
    pixels to render (border), None for the full frame; pairs_per_band,
    max_band_pixels, max_band_gathers: the unit of work between progress
    updates and cancel checks."""
    method: str = "MDLC"
    exact_below: int = 512
    cut: CutSettings = field(default_factory=CutSettings)
    indirect: VPLSettings = field(default_factory=VPLSettings)
    tree_builder: str = "agglomerative"
    eye_samples: int = 16
    filter_type: str = "BLACKMAN_HARRIS"
    filter_width: float = 1.5
    lights: LightSampling = field(default_factory=LightSampling)
    region: tuple[int, int, int, int] | None = None
    pairs_per_band: int = 1 << 21
    max_band_pixels: int = 4096
    max_band_gathers: int = 1 << 17
    seed: int = 0


METHODS = ("MDLC", "LIGHTCUTS", "EXACT")


@dataclass
class RenderStats:
    """Counts summed over the rendered pixels; the per-pixel figures of the
    MDLC paper's result tables are the properties."""
    width: int = 0
    height: int = 0
    method: str = ""
    triangles: int = 0
    dropped_triangles: int = 0
    light_points: int = 0  # including VPLs
    lights_per_instant: float = 0.0  # light points a gather point pairs with
    vpls: int = 0
    pixels: int = 0
    gather_points: int = 0
    eye_rays: int = 0
    shadow_rays: int = 0  # all shadow rays, VPL tracing excluded
    cut_pairs: int = 0  # pairs in the cuts (every pair for EXACT)
    max_cut: int = 0  # largest cut of a pixel (MDLC) or gather point (LIGHTCUTS)
    seconds: dict = field(default_factory=dict)
    """Wall time per stage of preparation and the whole render ("shade")."""
    core_seconds: dict = field(default_factory=dict)
    """Thread time summed over bands: eye rays and shading ("eye"), gather
    trees ("gather_trees"), the sum over pairs, exact or by cuts ("lights_sum")."""
    camera_inside: bool = False
    nonfinite: dict = field(default_factory=dict)
    """Non-finite values (NaN or Inf) the core produced, per RenderOutput
    pass ("combined", "depth", ...), only for passes that have any. The
    passes keep them: a caller that must hand finite values on (Blender)
    sanitises after reading this count, and tests assert it is empty."""

    def per_pixel(self, count: int) -> float:
        return count / max(1, self.pixels)

    @property
    def pairs_per_pixel(self) -> float:
        """Gather-light pairs of the discretised sum per pixel."""
        return self.per_pixel(self.gather_points) * self.lights_per_instant

    @property
    def cut_per_pixel(self) -> float:
        return self.per_pixel(self.cut_pairs)

    def summary(self) -> str:
        total = sum(self.seconds.values())
        return (f"{self.method}: {self.width}x{self.height} px, {self.triangles:,} triangles, "
                f"{self.light_points:,} light points"
                f"{f' ({self.vpls:,} VPLs)' if self.vpls else ''}, "
                f"{self.per_pixel(self.gather_points):.1f} gather points, "
                f"{self.pairs_per_pixel:,.0f} pairs, cut {self.cut_per_pixel:.1f} "
                f"({self.max_cut} max), {self.per_pixel(self.shadow_rays):.1f} shadow rays "
                f"per pixel; {self.shadow_rays / 1e6:.2f} M shadow rays, {total:.2f} s"
                + "".join(f"; {n:,} NaN/Inf in {name}" for name, n in self.nonfinite.items()))


@dataclass
class RenderOutput:
    """Pass images (H, W, C) float32, row 0 at the bottom."""
    combined: np.ndarray       # (H, W, 4) RGBA
    depth: np.ndarray          # (H, W, 1) view-axis distance, metres
    normal: np.ndarray         # (H, W, 3) world-space shading normal
    diffuse_color: np.ndarray  # (H, W, 3) albedo
    gather_points: np.ndarray  # (H, W, 1) gather points of the pixel
    cut_size: np.ndarray       # (H, W, 1) pairs in the pixel's cut(s)
    shadow_rays: np.ndarray    # (H, W, 1) shadow rays traced for the pixel
    error_bound: np.ndarray    # (H, W, 1) bound of |error| / pixel luminance
    stats: RenderStats


class Renderer:
    """Prepares a scene once (geometry, tracer, light points), then renders."""

    def __init__(self, scene: Scene, settings: RenderSettings):
        t0 = time.perf_counter()
        self.scene = scene
        self.settings = settings
        self.stats = RenderStats(width=scene.camera.width, height=scene.camera.height)
        self.camera = CameraModel(scene.camera)
        self.geometry = build_geometry(scene)
        self.stats.triangles = self.geometry.triangle_count
        self.stats.dropped_triangles = self.geometry.dropped_triangles
        t1 = time.perf_counter()
        g = self.geometry
        self.tracer = Tracer(g.vertices, g.triangles, g.camera_mask, g.shadow_mask, g.tri_time)
        t2 = time.perf_counter()
        self.materials = MaterialTable(scene)
        sampling = settings.lights
        self.lights = LightPoints.concatenate([
            discretise_lights(scene.lights, sampling),
            emissive_light_points(self.geometry, self.materials, sampling.emission,
                                  sampling.seed),
            world_light_points(scene, sampling)])
        vpls = trace_vpls(self.lights, self.geometry, self.materials, self.tracer,
                          settings.indirect, scene.time_instants)
        self.lights = LightPoints.concatenate([self.lights, vpls])
        self.stats.vpls = len(vpls)
        self.stats.light_points = len(self.lights)
        timed = int((self.lights.time >= 0).sum())
        self.stats.lights_per_instant = (len(self.lights) - timed
                                         + timed / max(1, scene.time_instants))
        self.filter = PixelFilter(settings.filter_type, settings.filter_width)
        t3 = time.perf_counter()
        if settings.method not in METHODS:
            raise ValueError(f"unknown method {settings.method!r}")
        self.stats.method = settings.method
        self.tree = self.node_bounds = None
        # A few hundred light points are cheaper summed exactly than cut: a
        # cut node costs about ten times an exact pair in bookkeeping.
        if settings.method != "EXACT" and len(self.lights) > settings.exact_below:
            self.tree = build_light_tree(self.lights, settings.tree_builder, sampling.seed,
                                         settings.cut.representatives)
            self.node_bounds = NodeBounds(self.tree)
        # The gather trees' split key weighs normals by the scene diagonal / 8.
        v = g.vertices
        self.normal_scale = float(np.linalg.norm(v.max(0) - v.min(0))) / 8.0 if len(v) else 1.0
        t4 = time.perf_counter()
        self.stats.seconds.update(geometry=t1 - t0, bvh=t2 - t1, lights=t3 - t2,
                                  light_tree=t4 - t3)

    def region(self) -> tuple[int, int, int, int]:
        cam = self.scene.camera
        if self.settings.region is None:
            return 0, 0, cam.width, cam.height
        x0, y0, x1, y1 = self.settings.region
        return max(0, x0), max(0, y0), min(cam.width, x1), min(cam.height, y1)

    def _light_sum(self, points: ShadingPoints, slot: np.ndarray, weight: np.ndarray,
                   n: int) -> dict:
        """The sum over pairs for the band's gather points `points` (of
        pixels `slot`, filter weights `weight`); per-pixel rgb, cut pairs,
        error bound (luminance) and shadow rays, and the thread seconds."""
        t0 = time.perf_counter()
        method = self.settings.method if self.tree is not None else "EXACT"
        floor = self.settings.cut.floor
        seconds = {}
        if len(points) == 0:  # nothing lit in this band
            zero = np.zeros(n)
            return dict(rgb=np.zeros((n, 3)), cut=zero, bound=zero, rays=zero, max_cut=0,
                        seconds=seconds)
        if method == "EXACT":
            radiance, rays = shade_exact(points, self.lights, self.tracer)
            rgb, rays = sum_by(slot, radiance, n), sum_by(slot, rays.astype(np.float64), n)
            cut = sum_by(slot, np.full(len(points), float(len(self.lights))), n)
            bound, max_cut = np.zeros(n), len(self.lights)
        elif method == "LIGHTCUTS":
            res = shade_lightcuts(points, weight * floor, self.lights, self.tree,
                                  self.node_bounds, self.tracer, self.settings.cut)
            rgb, bound = sum_by(slot, res.radiance, n), sum_by(slot, res.error_bound, n)
            cut = sum_by(slot, res.cut_size.astype(np.float64), n)
            rays = sum_by(slot, res.shadow_rays.astype(np.float64), n)
            max_cut = int(res.cut_size.max(initial=0))
        else:
            rgb, cut, bound, rays, max_cut = self._mdlc(points, slot, weight, n, seconds)
        seconds["lights_sum"] = time.perf_counter() - t0
        return dict(rgb=rgb, cut=cut, bound=bound, rays=rays, max_cut=max_cut,
                    seconds=seconds)

    def _mdlc(self, points: ShadingPoints, slot: np.ndarray, weight: np.ndarray, n: int,
              seconds: dict):
        """MDLC's sum for the band: one cut per pixel from the trees of light
        points that always exist, and, when some exist at one time instant
        only, one cut per pixel and instant from those instants' trees.
        Returns per-pixel rgb, cut pairs, error bound, shadow rays, and the
        largest cut."""
        tree, st = self.tree, self.settings
        floor = np.bincount(slot, weights=weight, minlength=n) * st.cut.floor
        t0 = time.perf_counter()
        always = np.where(tree.root_time < 0, tree.roots, -1)
        gather = build_gather_trees(points, slot, n, self.normal_scale, st.seed)
        seconds["gather_trees"] = time.perf_counter() - t0
        res = shade_cuts(points, gather, floor, self.lights, tree, self.node_bounds, self.tracer,
                         st.cut, st.cut.pixel_pairs, np.broadcast_to(always, (n, len(always))))
        out = [res.radiance, res.cut_size, res.error_bound, res.shadow_rays]
        max_cut = int(res.cut_size.max(initial=0))
        if (tree.root_time >= 0).any():
            instants = self.scene.time_instants
            key = slot.astype(np.int64) * instants + points.time
            order = np.argsort(key, kind="stable")
            groups, group = np.unique(key[order], return_inverse=True)
            sub = points.subset(order)
            t1 = time.perf_counter()
            gather = build_gather_trees(sub, group, len(groups), self.normal_scale, st.seed)
            seconds["gather_trees"] += time.perf_counter() - t1
            at = groups % instants
            roots = np.where(tree.root_time[None, :] == at[:, None], tree.roots[None, :], -1)
            sub_floor = np.bincount(group, weights=weight[order],
                                    minlength=len(groups)) * st.cut.floor
            res = shade_cuts(sub, gather, sub_floor, self.lights, tree, self.node_bounds,
                             self.tracer, st.cut, st.cut.pixel_pairs, roots)
            pixel = groups // instants
            for k, values in enumerate([res.radiance, res.cut_size, res.error_bound,
                                        res.shadow_rays]):
                out[k] = out[k] + sum_by(pixel, values.astype(np.float64), n)
            max_cut = max(max_cut, int(out[1].max(initial=0)))
        return (*out, max_cut)

    def _band(self, px: np.ndarray, py: np.ndarray) -> dict:
        """Render the pixels (px, py); returns per-pixel sums for the passes."""
        t0 = time.perf_counter()
        spp = max(1, self.settings.eye_samples)
        x, y, slot, weight = pixel_sample_positions(px, py, spp, self.filter, self.settings.seed)
        # Only a camera with depth of field samples the lens, only a scene
        # with motion the shutter.
        seed = self.settings.seed
        lens = lens_samples(px, py, spp, seed) if self.scene.camera.has_lens else None
        instants = self.scene.time_instants
        when = time_samples(px, py, spp, instants, seed) if instants > 1 else None
        s = trace_eye_samples(self.camera, self.geometry, self.materials, self.tracer,
                              x, y, slot, weight, lens, when, seed)
        t1 = time.perf_counter()
        lit = s.hit & ~s.holdout & (s.weight > 0) & (s.throughput.max(axis=1) > 0)
        # Each sample of a pixel uses another representative set, shifted per pixel.
        sample = np.arange(len(x)) % spp
        rep_set = sample + (px.astype(np.int64) * 7919 + py.astype(np.int64) * 104729)[slot]
        points = shading_points(s, lit, rep_set[lit])
        n = len(px)
        lights_sum = self._light_sum(points, slot[lit], s.weight[lit], n)
        direct = emitted_radiance(self.scene.lights, s.origin, s.direction, s.t) + s.emission
        # The background seen directly (unless the film is transparent) and
        # in mirrors and through glass.
        seen = ~s.hit & (s.covered | (not self.scene.film_transparent))
        direct[seen] += background(self.scene, s.direction[seen])
        direct *= s.weight[:, None] * s.throughput * ~s.holdout[:, None]

        def per_pixel(values):
            return sum_by(slot, values, n)

        w = s.weight[:, None]
        hit = s.covered[:, None]
        # Depth is not filtered (like Cycles' single-sample Z): take the sample
        # nearest the pixel centre.
        off2 = (x - np.repeat(px + 0.5, spp)) ** 2 + (y - np.repeat(py + 0.5, spp)) ** 2
        first = np.argmin(off2.reshape(n, spp), axis=1) + np.arange(n) * spp
        rgb = lights_sum["rgb"] + per_pixel(direct)
        floor = self.settings.cut.floor
        return dict(
            rgb=rgb,
            gathers=np.bincount(slot, weights=lit, minlength=n)[:, None],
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
            eye_rays=len(x))

    def _bands(self, pixels: int) -> list[tuple[int, int]]:
        """Contiguous runs of the region's pixels (row-major from the bottom),
        sized so each band costs about `pairs_per_band` pairs and holds at
        most `max_band_gathers` gather points: cancelling and progress stay
        responsive at any sample or light count."""
        st = self.settings
        spp = max(1, st.eye_samples)
        per_pixel = spp * len(self.lights)
        if self.tree is not None:  # a cut costs about its size, a few hundred at most
            per_cut = min(len(self.lights), st.cut.max_cut, 256)
            per_pixel = per_cut + spp if st.method == "MDLC" else spp * per_cut
        per = min(st.pairs_per_band // max(1, per_pixel), st.max_band_gathers // spp)
        per = int(np.clip(per, 16, st.max_band_pixels))
        return [(a, min(pixels, a + per)) for a in range(0, pixels, per)]

    def render(self, on_band=None, cancelled=None) -> RenderOutput:
        """Render the region. on_band(fraction_done, output) is called on this
        thread after each band; cancelled() -> True stops with Cancelled."""
        t0 = time.perf_counter()
        x0, y0, x1, y1 = self.region()
        w, h = x1 - x0, y1 - y0
        out = RenderOutput(combined=np.zeros((h, w, 4), np.float32),
                           depth=np.full((h, w, 1), BACKGROUND_DEPTH, np.float32),
                           normal=np.zeros((h, w, 3), np.float32),
                           diffuse_color=np.zeros((h, w, 3), np.float32),
                           gather_points=np.zeros((h, w, 1), np.float32),
                           cut_size=np.zeros((h, w, 1), np.float32),
                           shadow_rays=np.zeros((h, w, 1), np.float32),
                           error_bound=np.zeros((h, w, 1), np.float32), stats=self.stats)
        bands = self._bands(w * h)
        flat = dict(rgb=out.combined[..., :3].reshape(-1, 3), normal=out.normal.reshape(-1, 3),
                    albedo=out.diffuse_color.reshape(-1, 3), cut=out.cut_size.reshape(-1, 1),
                    gathers=out.gather_points.reshape(-1, 1), rays=out.shadow_rays.reshape(-1, 1),
                    bound=out.error_bound.reshape(-1, 1))
        alpha = out.combined[..., 3].reshape(-1)
        depth = out.depth.reshape(-1)
        back = hits = 0

        def job(band):
            a, b = band
            idx = np.arange(a, b)
            return band, self._band(x0 + idx % w, y0 + idx // w)

        pending = set()
        queue = list(bands)
        done = 0
        pool = parallel.band_pool()
        while queue or pending:
            while queue and len(pending) < parallel.THREADS + 1:
                pending.add(pool.submit(job, queue.pop(0)))
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                (a, b), res = f.result()
                sl = slice(a, b)
                for key, arr in flat.items():
                    arr[sl] = res[key]
                    _count_nonfinite(self.stats, PASS_OF[key], arr[sl])
                cov = res["coverage"][:, 0]
                cover = cov if self.scene.film_transparent else 1.0 - res["holdout"][:, 0]
                alpha[sl] = np.round(cover, 6)  # weights sum to 1 only up to rounding
                depth[sl] = res["depth"]
                _count_nonfinite(self.stats, "combined", alpha[sl])
                _count_nonfinite(self.stats, "depth", depth[sl])
                self.stats.pixels += b - a
                self.stats.gather_points += int(res["gathers"].sum())
                self.stats.eye_rays += res["eye_rays"]
                self.stats.cut_pairs += int(res["cut"].sum())
                self.stats.max_cut = max(self.stats.max_cut, res["max_cut"])
                for key, sec in res["core_seconds"].items():
                    self.stats.core_seconds[key] = self.stats.core_seconds.get(key, 0.0) + sec
                back += res["back"]
                hits += res["hits"]
                done += b - a
            if cancelled is not None and cancelled():
                for f in pending:
                    f.cancel()
                wait(pending)
                raise Cancelled()
            if on_band is not None:
                on_band(done / max(1, w * h), out)
        self.stats.shadow_rays = self.tracer.shadow_rays
        self.stats.camera_inside = hits > 0 and back > 0.95 * self.stats.eye_rays
        self.stats.seconds["shade"] = time.perf_counter() - t0
        return out


#: The RenderOutput pass each of render()'s per-band arrays is part of.
PASS_OF = dict(rgb="combined", normal="normal", albedo="diffuse_color", cut="cut_size",
               gathers="gather_points", rays="shadow_rays", bound="error_bound")


def _count_nonfinite(stats: RenderStats, name: str, values: np.ndarray) -> None:
    """Add the NaN and Inf among `values` (part of pass `name`) to stats.nonfinite."""
    bad = values.size - int(np.count_nonzero(np.isfinite(values)))
    if bad:
        stats.nonfinite[name] = stats.nonfinite.get(name, 0) + bad


def render(scene: Scene, settings: RenderSettings | None = None, on_band=None,
           cancelled=None) -> RenderOutput:
    """Convenience: prepare and render in one call."""
    return Renderer(scene, settings or RenderSettings()).render(on_band, cancelled)
