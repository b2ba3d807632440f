"""Light paths where the camera looks: VPLs kept in proportion to their
estimated contribution to the image (Georgiev and Slusallek 2010, "Simple
and robust iterative importance sampling of virtual point lights").

In a room lit through a window, most light paths from the sun or the sky
end on the outside of the walls: VPLs no pixel sees (the sun room keeps
4,500 of its 67,000 inside). Here

- pilot points are the first surfaces PILOT_POINTS eye rays hit, spread
  evenly over the frame (pilot_points);
- a VPL's importance is its luminance times the mean, over K random pilot
  points x, of cos_y cos_x / max(d^2, c^2) x visibility x x's reflectance
  (luminance of its diffuse albedo plus specular F0): what it adds to the
  pilot points, up to a constant (contributions);
- a VPL is kept with probability p = clip(importance / target, FLOOR, 1)
  and its intensity divided by p, so every VPL's light stays unbiased
  (E[kept / p] = 1 for any p > 0); `target` is TARGET_SHARE x the mean
  importance of a pilot batch's seen VPLs, so VPLs most pixels see are all
  kept and VPLs no pilot point sees are kept one in 1 / FLOOR;
- a pilot batch of paths / PILOT_SHARE paths measures the mean p per VPL,
  and the render traces paths / that mean, rounded to a power of two
  times paths (at most MAX_OVERSAMPLING x paths, and MAX_PATHS unless
  paths is more): about the VPLs `paths` would leave in a scene the camera
  sees all of, now where it looks. The power of two keeps a moving
  camera's paths, hence its VPLs, mostly the same from frame to frame.

The world's directions follow the same pilot points (world_guide): a
direction is chosen in proportion to the light the pilot points receive
from it, so a sky seen through a window becomes directions through the
window, not mostly ones the walls block.

Only surface VPLs are thinned (volume VPLs light media, which the pilot
points do not sample), and the pilot follows no mirror: light only seen
in a mirror is kept one in 1 / FLOOR, unbiased but noisier.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..shading.table import MaterialTable
from ..camera.model import CameraModel
from ..jit import jit
from ..sampling import cosine_hemisphere, rng, stratified_square, to_frames
from ..scene import LUMINANCE
from ..settings import VPLSettings
from ..trace.geometry import Geometry
from ..trace.surface import surface_hits
from ..trace.tracer import Tracer, surface_steps
from .world import direction_to_uv, pixel_directions

PILOT_POINTS = 1024
K = 16             # pilot points each VPL's importance is estimated with
FLOOR = 0.05       # least probability of keeping a VPL
TARGET_SHARE = 0.25
PILOT_SHARE = 8
MAX_OVERSAMPLING = 16
MAX_PATHS = 4_000_000  # paths traced at most, unless `paths` asks for more
CHUNK = 1 << 16    # VPLs per batch of K shadow rays
WORLD_RAYS = 128   # rays per pilot point that find the world's visible part
WORLD_BINS = (8, 16)  # rows, columns of the bins the world's guide is tabulated on
WORLD_FLOOR = 0.25 # share of the world's directions still chosen by luminance alone


@dataclass
class PilotPoints:
    """P surface points the camera sees: position (P, 3), already off the
    surface on the camera's side; normal (P, 3) shading normal facing the
    camera; reflectance (P,) luminance of diffuse albedo plus specular F0."""
    position: np.ndarray
    normal: np.ndarray
    reflectance: np.ndarray

    def __len__(self) -> int:
        return len(self.position)


def pilot_points(camera: CameraModel, geometry: Geometry, materials: MaterialTable,
                 tracer: Tracer, seed: int, count: int = PILOT_POINTS) -> PilotPoints:
    """First hits of `count` eye rays jittered over the frame (pinhole,
    time instant 0); rays that miss or hit black surfaces are dropped."""
    u = stratified_square(count, seed)
    x, y = u[:, 0] * camera.cam.width, u[:, 1] * camera.cam.height
    time = None if camera.motion is None and not (geometry.tri_time >= 0).any() \
        else np.zeros(count, np.int32)
    o, d, tmax = camera.generate_rays(x, y, None, time)
    tri, t, bu, bv = tracer.intersect(o, d, tmax, time)
    hit = tri >= 0
    if not hit.any():
        return PilotPoints(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
    sh = surface_hits(geometry, o[hit], d[hit], tri[hit], t[hit], bu[hit], bv[hit])
    lobes = materials.shade(sh, geometry).lobes
    reflectance = (lobes.diffuse + lobes.f0) @ LUMINANCE
    keep = reflectance > 0
    steps = surface_steps(sh.position, sh.geometric_normal)
    return PilotPoints((sh.position + steps)[keep], sh.normal[keep], reflectance[keep])


def _f64(*arrays):
    return [np.ascontiguousarray(x, np.float64) for x in arrays]


@jit
def _pilot_terms(position, normal, pick, pilot_position, pilot_normal, reflectance, clamp2,
                 g, w, dist):
    """Per VPL r and its k-th pilot point x = pick[r, k] (row r K + k of g,
    w, dist): g = cos_y cos_x / max(d^2, clamp2) x x's reflectance, 0 where
    either faces away; w the unit direction from the VPL to x, dist the
    distance."""
    for r in range(pick.shape[0]):
        for k in range(pick.shape[1]):
            row = r * pick.shape[1] + k
            x = pick[r, k]
            vx = pilot_position[x, 0] - position[r, 0]
            vy = pilot_position[x, 1] - position[r, 1]
            vz = pilot_position[x, 2] - position[r, 2]
            d2 = vx * vx + vy * vy + vz * vz
            d = math.sqrt(max(d2, 1e-30))
            vx, vy, vz = vx / d, vy / d, vz / d
            w[row, 0], w[row, 1], w[row, 2] = vx, vy, vz
            dist[row] = d
            cos_y = normal[r, 0] * vx + normal[r, 1] * vy + normal[r, 2] * vz
            cos_x = -(pilot_normal[x, 0] * vx + pilot_normal[x, 1] * vy
                      + pilot_normal[x, 2] * vz)
            g[row] = 0.0
            if cos_y > 0.0 and cos_x > 0.0:
                g[row] = cos_y * cos_x * reflectance[x] / max(d2, clamp2)


def contributions(position: np.ndarray, normal: np.ndarray, intensity: np.ndarray,
                  pilot: PilotPoints, clamp2: float, tracer: Tracer, gen) -> np.ndarray:
    """Importance (N,) of VPLs at position with normal (N, 3) and RGB
    intensity (N, 3) (W/sr): luminance x the mean over K random pilot
    points of cos_y cos_x / max(d^2, clamp2) x visibility x reflectance."""
    n = len(position)
    out = np.zeros(n)
    if n == 0 or len(pilot) == 0:
        return out
    lum = np.maximum(intensity @ LUMINANCE, 0.0)
    position, normal = _f64(position, normal)
    for a in range(0, n, CHUNK):
        b = min(n, a + CHUNK)
        j = gen.integers(0, len(pilot), (b - a, K))
        g, w, dist = np.empty((b - a) * K), np.empty(((b - a) * K, 3)), np.empty((b - a) * K)
        _pilot_terms(position[a:b], normal[a:b], j, *_f64(pilot.position, pilot.normal,
                                                          pilot.reflectance),
                     max(clamp2, 1e-12), g, w, dist)
        rows = np.nonzero(g > 0)[0]
        if len(rows):
            blocked = tracer.occluded(position[a + rows // K], w[rows], dist[rows])
            g[rows[blocked]] = 0.0
        out[a:b] = lum[a:b] * g.reshape(-1, K).mean(axis=1)
    return out


class Thinning:
    """Keeps a VPL with probability clip(importance / target, FLOOR, 1),
    its intensity divided by that probability (module docstring)."""

    def __init__(self, pilot: PilotPoints, clamp2: float, tracer: Tracer, target: float,
                 seed: int):
        self.pilot, self.clamp2, self.tracer, self.target = pilot, clamp2, tracer, target
        self.gen = rng(seed)

    def probability(self, position, normal, intensity) -> np.ndarray:
        phi = contributions(position, normal, intensity, self.pilot, self.clamp2,
                            self.tracer, self.gen)
        return np.clip(phi / self.target, FLOOR, 1.0)

    def __call__(self, position, normal, intensity) -> np.ndarray:
        """Per VPL, the factor its intensity is scaled by: 1 / p if kept, 0 if not."""
        p = self.probability(position, normal, intensity)
        kept = self.gen.random(len(p)) < p
        return np.where(kept, 1.0 / p, 0.0)


class _Recorder:
    """A pilot batch's accept hook: records the importance of every VPL
    and keeps none."""

    def __init__(self, pilot, clamp2, tracer, seed):
        self.pilot, self.clamp2, self.tracer = pilot, clamp2, tracer
        self.gen = rng(seed)
        self.phi = []

    def __call__(self, position, normal, intensity):
        self.phi.append(contributions(position, normal, intensity, self.pilot, self.clamp2,
                                      self.tracer, self.gen))
        return np.zeros(len(position))


@dataclass
class PathPlan:
    """What the pilot batch decided: paths to trace and the Thinning that
    keeps their VPLs (None: keep all)."""
    paths: int
    thinning: Thinning | None


def plan_paths(trace, settings: VPLSettings, pilot: PilotPoints, clamp2: float,
               tracer: Tracer) -> PathPlan:
    """Run a pilot batch through `trace(settings, accept)` (lights/vpl.py
    trace_vpls with its other arguments bound) and plan the render's paths."""
    if len(pilot) == 0:
        return PathPlan(settings.paths, None)
    record = _Recorder(pilot, clamp2, tracer, settings.seed + 7919)
    pilot_paths = max(1, settings.paths // PILOT_SHARE)
    trace(replace(settings, paths=pilot_paths, seed=settings.seed + 104729), record)
    phi = np.concatenate(record.phi) if record.phi else np.zeros(0)
    seen = phi[phi > 0]
    if len(seen) == 0:
        return PathPlan(settings.paths, None)
    target = TARGET_SHARE * float(seen.mean())
    mean_p = float(np.clip(phi / target, FLOOR, 1.0).mean())
    # Paths in octaves of `paths`: a camera that moves a little keeps the
    # same paths, so the same candidate VPLs and the same random choices,
    # and an animation does not flicker.
    most = max(settings.paths, min(settings.paths * MAX_OVERSAMPLING, MAX_PATHS))
    octave = 2.0 ** np.ceil(np.log2(1.0 / mean_p) - 0.25)
    paths = int(min(most, settings.paths * octave))
    # A path's flux is the light's over the paths traced: the render's VPLs
    # are pilot_paths / paths as bright as the pilot's.
    thinning = Thinning(pilot, clamp2, tracer, target * pilot_paths / paths,
                        settings.seed + 7907)
    return PathPlan(paths, thinning)


def world_guide(pilot: PilotPoints | None, tracer: Tracer, seed: int):
    """A guide for lights/world.py world_grid: from weights (h, w)
    (luminance x solid angle per grid pixel), weights in proportion to
    WORLD_FLOOR x themselves + (1 - WORLD_FLOOR) x the light the pilot
    points receive through each of WORLD_BINS bins, spread over a bin's
    pixels by their own weight. Pilot rays: WORLD_RAYS per point, half by
    the weights, half cosine-weighted, combined by the balance heuristic.
    None without pilot points; weights unchanged if no ray escapes."""
    if pilot is None or len(pilot) == 0:
        return None

    def guide(weight: np.ndarray, solid_angle: np.ndarray) -> np.ndarray:
        h, w = weight.shape
        total = weight.sum()
        if total <= 0:
            return weight
        gen = rng(seed)
        n = len(pilot) * WORLD_RAYS
        x = np.repeat(np.arange(len(pilot)), WORLD_RAYS)
        normal = pilot.normal[x]
        by_weight = np.arange(n) % 2 == 0
        d = np.empty((n, 3))
        cdf = np.cumsum(weight.ravel())
        m = int(by_weight.sum())
        idx = np.minimum(np.searchsorted(cdf, gen.random(m) * cdf[-1], side="right"), h * w - 1)
        d[by_weight] = pixel_directions(idx // w, idx % w, gen.random((m, 2)), h, w)
        d[~by_weight] = to_frames(cosine_hemisphere(gen.random((n - m, 2))), normal[~by_weight])
        uv = direction_to_uv(d)
        row = np.minimum((uv[:, 1] * h).astype(np.int64), h - 1)
        col = np.minimum((uv[:, 0] * w).astype(np.int64), w - 1)
        cos = np.einsum("ij,ij->i", d, normal)
        lum = weight[row, col] / solid_angle[row]
        pdf = 0.5 * lum / total + 0.5 * np.clip(cos, 0.0, None) / np.pi
        f = np.clip(cos, 0.0, None) * lum * pilot.reflectance[x]
        rows = np.nonzero(f > 0)[0]
        if len(rows):
            f[rows[tracer.occluded(pilot.position[x[rows]], d[rows], np.full(len(rows), np.inf))]] = 0.0
        value = np.where(f > 0, f / np.maximum(pdf, 1e-300), 0.0)
        bh, bw = max(1, h // WORLD_BINS[0]), max(1, w // WORLD_BINS[1])
        nb = ((h + bh - 1) // bh, (w + bw - 1) // bw)
        seen = np.zeros(nb)
        np.add.at(seen, (row // bh, col // bw), value)
        if seen.sum() <= 0:
            return weight
        bin_rows, bin_cols = np.arange(h) // bh, np.arange(w) // bw
        in_bin = np.zeros(nb)
        np.add.at(in_bin, (bin_rows[:, None], bin_cols[None, :]), weight)
        share = np.where(in_bin > 0, seen / np.maximum(in_bin, 1e-300), 0.0)
        guided = weight * share[bin_rows[:, None], bin_cols[None, :]]
        return (1.0 - WORLD_FLOOR) * guided / guided.sum() + WORLD_FLOOR * weight / total
    return guide
