"""Render settings: the method and its cuts (CutSettings), how lights become
light points (LightSampling), indirect light (VPLSettings), all in one
RenderSettings."""
from __future__ import annotations

from dataclasses import dataclass, field

METHODS = ("MDLC", "LIGHTCUTS", "EXACT")


@dataclass
class CutSettings:
    """error_ratio: largest error bound of a cut pair relative to the
    group's estimate; floor: radiance (W/(m^2 sr), display white = 1) below
    which the threshold is taken relative to the floor instead, so black
    regions do not refine to the limit; max_cut: most pairs per cut (per
    pixel, or per gather point for Lightcuts); pixel_pairs: MDLC's pairs may
    keep a bound of error_ratio x the pixel's estimate x min(1,
    sqrt(pixel_pairs / cut size)): a pixel's error is the sum of the errors
    of its cut's pairs, which grows like the square root of their number
    (one cut per pixel replaces the cuts of its gather points, whose errors
    averaged out). Calibrated in tools/bench_mdlc.py so that 99% of pixels
    stay within 2x error_ratio of the exact sum; a pixel with more gather
    points than eye samples (volume points) gets pixel_pairs x sqrt(their
    ratio) (renderer/band.py)."""
    error_ratio: float = 0.02
    floor: float = 1e-3
    max_cut: int = 4000
    pixel_pairs: float = 20.0


@dataclass
class LightSampling:
    """How many points each light becomes: the brightest light of each kind
    gets `area`, `sphere` or `sun` points, the others in proportion to their
    power (at least 1). world_importance: choose the world's directions
    by the light the surfaces the camera sees receive from them
    (lights/importance.py; False: by the world's luminance alone)."""
    area: int = 64
    sphere: int = 16
    sun: int = 16
    emission: int = 1024  # for all emissive surfaces together, as many for emissive media
    world: int = 1024  # directions the world background becomes
    seed: int = 0
    world_importance: bool = False


@dataclass
class VPLSettings:
    """paths: light paths traced (0 = no indirect light); bounces: most
    surface hits per path (Cycles' diffuse bounces); clamp: the smallest
    distance a VPL lights at, as a fraction of the scene's half-diagonal
    (a small set on a 30 m ground plane, lit by forest.exr with 2 bounces,
    renders 1.5% darker than Cycles at 0.01 and 3.5% at 0.05);
    compensation: compensate the clamp's bias (gather/compensation.py;
    False: the light it removes is lost); importance: keep VPLs in
    proportion to what the camera sees of them and trace more paths to
    make up (lights/importance.py; False: every path's VPLs, `paths`
    paths)."""
    paths: int = 0
    bounces: int = 4
    clamp: float = 0.01
    seed: int = 0
    compensation: bool = False
    importance: bool = False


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
    updates and cancel checks; light_passes: also split the light into
    Cycles' diffuse, glossy, transmission and volume passes (passes.py);
    volume_samples: distance samples (volume gather points) per eye-ray
    segment through media; edge_samples: eye samples of the pixels a first
    pass finds on high-contrast edges (renderer/schedule.py), rendered
    again with them (0, or no more than eye_samples: no second pass)."""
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
    light_passes: bool = False
    volume_samples: int = 8
    edge_samples: int = 0
