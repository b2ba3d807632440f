"""The film: the pass images a render writes (RenderOutput), its counts
(RenderStats), and the Film that writes each band's BandResult into them.

Pass images are (H, W, C) float32 with row 0 at the bottom, scene-linear.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..passes import SLOTS
from ..trace.tracer import Tracer
from .memory import peak_resident_bytes

if TYPE_CHECKING:  # renderer/band.py imports this module
    from .band import BandResult

BACKGROUND_DEPTH = 1.0e10  # Blender's Depth for rays that hit nothing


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
    light_paths: int = 0  # light paths traced for the VPLs (lights/importance.py may add some)
    pixels: int = 0
    gather_points: int = 0
    eye_rays: int = 0
    shadow_rays: int = 0  # all shadow rays, VPL tracing excluded
    cut_pairs: int = 0  # pairs in the cuts (every pair for EXACT)
    max_cut: int = 0  # largest cut of a pixel (MDLC) or gather point (LIGHTCUTS)
    edge_pixels: int = 0  # pixels the edge pass rendered again (RenderSettings.edge_samples)
    seconds: dict = field(default_factory=dict)
    """Wall time per stage of preparation and the whole render ("shade")."""
    core_seconds: dict = field(default_factory=dict)
    """Thread time summed over bands: eye rays and shading ("eye"), gather
    trees ("gather_trees"), the sum over pairs, exact or by cuts ("lights_sum")."""
    ray_seconds: dict = field(default_factory=dict)
    """Thread time inside Embree per kind of ray ("camera", "shadow", and
    "light" for VPL paths, traced while preparing), and with media the
    walks through them of the render's eye and shadow rays ("media",
    boundary queries and voxels included)."""
    peak_memory: int = 0
    """Peak resident memory of the process at the end of the render, bytes."""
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
                + (f", peak memory {self.peak_memory / 2 ** 20:,.0f} MiB" if self.peak_memory else "")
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
    written: np.ndarray | None = None  # (H, W) bool: pixels rendered so far
    emission: np.ndarray | None = None  # (H, W, 3) emitters seen directly (part of combined)
    environment: np.ndarray | None = None  # (H, W, 3) the world seen directly
    light_groups: np.ndarray | None = None
    """(H, W, G, 3) the part of combined's RGB of each of the scene's G light
    groups (Scene.light_groups), None without groups."""
    light_passes: np.ndarray | None = None
    """(H, W, passes.SLOTS, 3) the part of combined's RGB of each light pass
    (passes.LIGHT_PASSES; not divided by colour: passes.light_pass_images),
    None unless RenderSettings.light_passes."""
    glossy_color: np.ndarray | None = None  # (H, W, 3) with light_passes
    transmission_color: np.ndarray | None = None  # (H, W, 3) with light_passes


#: The RenderOutput pass each of a BandResult's per-pixel arrays is part of.
PASS_OF = dict(rgb="combined", normal="normal", albedo="diffuse_color", cut="cut_size",
               gathers="gather_points", rays="shadow_rays", bound="error_bound",
               emission="emission", environment="environment", glossy_color="glossy_color",
               transmission_color="transmission_color", light_groups="light_groups",
               light_passes="light_passes")


def _count_nonfinite(stats: RenderStats, name: str, values: np.ndarray) -> None:
    """Add the NaN and Inf among `values` (part of pass `name`) to stats.nonfinite."""
    bad = values.size - int(np.count_nonzero(np.isfinite(values)))
    if bad:
        stats.nonfinite[name] = stats.nonfinite.get(name, 0) + bad


class Film:
    """The passes of a w x h region (`output`, whose stats are `stats`) and
    the counts summed over the bands written so far. Pixels are numbered
    row-major from the bottom; add() writes the run [a, b) of them."""

    def __init__(self, w: int, h: int, stats: RenderStats, film_transparent: bool,
                 light_groups: int = 0, light_passes: bool = False):
        self.stats = stats
        self.film_transparent = film_transparent
        out = RenderOutput(combined=np.zeros((h, w, 4), np.float32),
                           depth=np.full((h, w, 1), BACKGROUND_DEPTH, np.float32),
                           normal=np.zeros((h, w, 3), np.float32),
                           diffuse_color=np.zeros((h, w, 3), np.float32),
                           gather_points=np.zeros((h, w, 1), np.float32),
                           cut_size=np.zeros((h, w, 1), np.float32),
                           shadow_rays=np.zeros((h, w, 1), np.float32),
                           error_bound=np.zeros((h, w, 1), np.float32), stats=stats,
                           written=np.zeros((h, w), bool),
                           emission=np.zeros((h, w, 3), np.float32),
                           environment=np.zeros((h, w, 3), np.float32),
                           light_groups=np.zeros((h, w, light_groups, 3), np.float32)
                           if light_groups else None)
        if light_passes:
            out.light_passes = np.zeros((h, w, SLOTS, 3), np.float32)
            out.glossy_color = np.zeros((h, w, 3), np.float32)
            out.transmission_color = np.zeros((h, w, 3), np.float32)
        self.output = out
        self.flat = dict(rgb=out.combined[..., :3].reshape(-1, 3),
                         normal=out.normal.reshape(-1, 3),
                         albedo=out.diffuse_color.reshape(-1, 3),
                         cut=out.cut_size.reshape(-1, 1), gathers=out.gather_points.reshape(-1, 1),
                         rays=out.shadow_rays.reshape(-1, 1), bound=out.error_bound.reshape(-1, 1),
                         emission=out.emission.reshape(-1, 3),
                         environment=out.environment.reshape(-1, 3))
        for key in ("light_groups", "light_passes", "glossy_color", "transmission_color"):
            image = getattr(out, key)
            if image is not None:  # one row per pixel
                self.flat[key] = image.reshape(w * h, *image.shape[2:])
        self.alpha = out.combined[..., 3].reshape(-1)
        self.depth = out.depth.reshape(-1)
        self.written = out.written.reshape(-1)
        self.back = self.hits = 0

    def add(self, a: int, b: int, res: BandResult) -> None:
        """Write the band of pixels [a, b) into the passes and its counts
        into the stats."""
        self.write(slice(a, b), res)
        self.stats.pixels += b - a

    def write(self, sl, res: BandResult) -> None:
        """Write a band's pixels `sl` (a slice or indices) into the passes,
        replacing what they held, and add its counts to the stats (except
        pixels)."""
        for key, arr in self.flat.items():
            arr[sl] = getattr(res, key)
            _count_nonfinite(self.stats, PASS_OF[key], arr[sl])
        cov = res.coverage[:, 0]
        cover = cov if self.film_transparent else 1.0 - res.holdout[:, 0]
        self.alpha[sl] = np.round(cover, 6)  # weights sum to 1 only up to rounding
        self.depth[sl] = res.depth
        self.written[sl] = True
        _count_nonfinite(self.stats, "combined", self.alpha[sl])
        _count_nonfinite(self.stats, "depth", self.depth[sl])
        stats = self.stats
        stats.gather_points += int(res.gathers.sum())
        stats.eye_rays += res.eye_rays
        stats.cut_pairs += int(res.cut.sum())
        stats.max_cut = max(stats.max_cut, res.max_cut)
        for key, sec in res.core_seconds.items():
            stats.core_seconds[key] = stats.core_seconds.get(key, 0.0) + sec
        self.back += res.back
        self.hits += res.hits

    def finish(self, tracer: Tracer, rays_before: int = 0,
               seconds_before: dict | None = None) -> None:
        """The counts known once every band is in: the shadow rays traced and
        the time inside Embree (beyond the tracer's counts before this
        render: rays_before, seconds_before), the peak memory, and whether
        the camera saw mostly back faces (inside an object)."""
        before = seconds_before or {}
        self.stats.shadow_rays = tracer.shadow_rays - rays_before
        self.stats.ray_seconds = {k: v - before.get(k, 0.0) if k != "light" else v
                                  for k, v in tracer.seconds.items()}
        self.stats.peak_memory = peak_resident_bytes()
        self.stats.camera_inside = self.hits > 0 and self.back > 0.95 * self.stats.eye_rays
