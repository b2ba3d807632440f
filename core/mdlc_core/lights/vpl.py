"""Indirect light as virtual point lights (instant radiosity, Keller 1997).

`paths` light paths start on the light points, chosen in proportion to
their power (luminance), and bounce diffusely through the scene; every
surface a path hits gets a VPL, an ORIENTED light point on the lit side of
the surface carrying the path's flux Phi times the diffuse albedo over pi
(a Lambertian reflector of flux Phi rho has radiant intensity
Phi rho cos / pi). Paths continue in cosine-weighted directions up to
`bounces` hits, with Russian roulette on the albedo after the first.
Gather points shade VPLs like any light, so VPLs at hit k carry light that
has bounced k times off diffuse surfaces: Cycles' diffuse bounces = k.
In media, segments may scatter instead and leave volume VPLs (OMNI points
with the medium's Henyey-Greenstein lobe about the light's direction),
each scattering counting as a bounce (volume/paths.py).

Emission per light kind: OMNI points uniformly over the sphere, or over a
spot's cone (weighted by the spot mask), ORIENTED points cosine-weighted about their normal
(weighted by the spread), DIRECTIONAL points as parallel rays through a
disk covering the scene.

The singularity: a VPL lights a point at distance d with 1 / d^2, which
spikes near the VPL (bright splotches near corners). VPLs clamp d^2 from
below at (clamp x the scene's bounding-box half-diagonal)^2, a bias that
removes some light near corners; it is what `clamp` trades, measured by
tools/bench_vpl_clamp.py (docs/benchmarks.md). Light reflected by glossy
surfaces onto others (caustics) is not carried.
"""
from __future__ import annotations

import numpy as np

from ..shading.table import LIGHT_PATH_RAY, MaterialTable
from ..cuts.pair_terms import spot_attenuation, spread_attenuation
from ..sampling import cone_directions, cosine_hemisphere, rng, sobol_02, to_frames
from ..scene import LUMINANCE
from ..settings import VPLSettings
from ..trace.geometry import Geometry
from ..trace.surface import surface_hits
from ..trace.tracer import Tracer, offset_origins, surface_steps
from ..volume.paths import phase_directions, segment_fates
from .points import DIRECTIONAL, NO_SPOT, OMNI, ORIENTED, VPL_SOURCE, LightPoints, make_points



def _spot_cones(lights: LightPoints):
    """(axis (N, 3), cos of the half-angle (N,)) of the cone each light point
    emits into: a spot's cone when its transform keeps angles (uniform
    scale), else the whole sphere (cos = -1)."""
    n = len(lights)
    axis = np.tile([0.0, 0.0, 1.0], (n, 1))
    cos = np.full(n, -1.0)
    spot = np.nonzero((lights.kind == OMNI) & (lights.spot_cos_half > NO_SPOT))[0]
    if len(spot):
        to_world = np.linalg.inv(lights.spot_to_local[spot])
        gram = np.einsum("nki,nkj->nij", to_world, to_world)
        scale = np.trace(gram, axis1=1, axis2=2) / 3.0
        conformal = np.abs(gram - scale[:, None, None] * np.eye(3)).max(axis=(1, 2)) \
            <= 1e-6 * scale
        a = -to_world[:, :, 2]
        axis[spot] = a / np.linalg.norm(a, axis=1, keepdims=True)
        cos[spot] = np.where(conformal, lights.spot_cos_half[spot], -1.0)
    return axis, cos


def scene_sphere(geometry: Geometry) -> tuple[np.ndarray, float]:
    """Centre (3,) and radius (m, the half-diagonal) of the geometry's
    bounding box; the clamp distance is clamp x that radius."""
    lo, hi = geometry.vertices.min(axis=0), geometry.vertices.max(axis=0)
    return 0.5 * (lo + hi).astype(np.float64), max(0.5 * float(np.linalg.norm(hi - lo)), 1e-6)


def clamp_distance(geometry: Geometry, clamp: float) -> float:
    """The VPL clamp distance c (m): clamp x the scene's half-diagonal. A
    VPL's 1 / d^2 is at most 1 / c^2 (min_distance2), and the clamp's
    compensation traces rays of length c (gather/compensation.py)."""
    return clamp * scene_sphere(geometry)[1]


def light_power(lights: LightPoints, scene_radius: float, cone_cos: np.ndarray) -> np.ndarray:
    """Flux (N, 3) each light point emits, W, before spot masks and spreads
    (which weight the sampled directions): I times the solid angle of its
    cone for OMNI (4 pi without a spot), pi I for ORIENTED, E pi R^2 through
    the scene's bounding disk for DIRECTIONAL."""
    scale = np.select([lights.kind == OMNI, lights.kind == ORIENTED],
                      [2.0 * np.pi * (1.0 - cone_cos), np.pi], np.pi * scene_radius ** 2)
    return lights.intensity * scale[:, None]


def emission_uniforms(count: int, gen) -> np.ndarray:
    """(count, 2) uniforms for the rays' positions and directions: a
    digit-scrambled (0, 2)-net (sampling.sobol_02) in random order, so the
    rays through a small window of a large sun disk are as many as its area
    says (random points let that count vary by 1 / sqrt(count through it))
    and the order does not pair with the light picked (stratified by index)."""
    x, y = sobol_02(count)
    mask = gen.integers(0, 1 << 32, 2, dtype=np.uint64)
    u = np.stack([x ^ mask[0], y ^ mask[1]], axis=1).astype(np.float64)
    u = (u + gen.random((count, 2))) * (1.0 / 2.0 ** 32)
    return u[gen.permutation(count)]


def emit_rays(lights: LightPoints, count: int, centre: np.ndarray, radius: float, gen):
    """`count` rays leaving the lights: (origins, directions, flux (count, 3),
    light point of each), each ray's flux estimate divided by count (their
    sum estimates the lights' total emitted flux)."""
    cone_axis, cone_cos = _spot_cones(lights)
    power = light_power(lights, radius, cone_cos)
    lum = np.maximum(power @ LUMINANCE, 0.0)
    cdf = np.cumsum(lum)
    pick = (np.arange(count) + gen.random(count)) / count * cdf[-1]
    li = np.minimum(np.searchsorted(cdf, pick, side="right"), len(lights) - 1)
    flux = power[li] * (cdf[-1] / (count * np.maximum(lum[li], 1e-300)))[:, None]
    u = emission_uniforms(count, gen)
    kind = lights.kind[li]
    origin = lights.position[li].copy()
    # OMNI: the whole sphere, or a spot's cone (its solid angle is in `power`).
    direction = cone_directions(u, cone_cos[li])
    oriented = kind == ORIENTED
    if oriented.any():
        n = lights.normal[li[oriented]]
        direction[oriented] = to_frames(cosine_hemisphere(u[oriented]), n)
        tan_h = lights.spread_tan[li[oriented]]
        if np.isfinite(tan_h).any():
            cos_e = np.einsum("ij,ij->i", direction[oriented], n)
            flux[oriented] *= spread_attenuation(cos_e, tan_h,
                                                 lights.spread_norm[li[oriented]])[:, None]
    spot = (kind == OMNI) & (lights.spot_cos_half[li] > NO_SPOT)
    if spot.any():
        direction[spot] = to_frames(direction[spot], cone_axis[li[spot]])
        local = np.einsum("nij,nj->ni", lights.spot_to_local[li[spot]], direction[spot])
        flux[spot] *= spot_attenuation(local, lights.spot_cos_half[li[spot]],
                                       lights.spot_smooth[li[spot]])[:, None]
    sun = kind == DIRECTIONAL
    if sun.any():
        towards = lights.position[li[sun]]
        r = np.sqrt(u[sun, 0]) * radius
        phi = 2.0 * np.pi * u[sun, 1]
        disk = np.stack([r * np.cos(phi), r * np.sin(phi), np.full(len(r), 2.0 * radius)], 1)
        origin[sun] = centre + to_frames(disk, towards)
        direction[sun] = -towards
    return origin, direction, flux, li


def _scattered(fate, sc, origin, direction, flux, group, time, still, tracer, time_instants,
               clamp2, out, gen, more: bool, bounce: int):
    """The volume VPLs of the path segments sc that scatter (appended to
    out) and, when `more` bounces follow, the paths that continue from
    them (origin, direction, flux, group, time, still; Russian roulette on
    the scattered share), else None; `bounce` the VPLs' bounce count."""
    flux_s = flux[sc] * fate.scatter_factor[sc]
    position = fate.position[sc]
    t_still = None
    if time is not None:
        t_still = still[sc].copy()
        seg = np.nonzero(t_still)[0]
        reach = np.linalg.norm(position[seg] - origin[sc][seg], axis=1)
        t_still[seg] = ~tracer.light_blocked_by_moving(origin[sc][seg], direction[sc][seg], reach)
    intensity = flux_s / (4.0 * np.pi)  # the isotropic part; the lobe is phase_ratio
    g = fate.anisotropy[sc]
    axis = np.where((g >= 0)[:, None], direction[sc], -direction[sc])
    keep = intensity @ LUMINANCE > 0
    at = -1
    if time is not None:
        at = np.where(t_still, -1, time[sc])[keep]
        intensity[t_still] /= time_instants
    out.append(make_points(OMNI, position[keep], axis[keep], intensity[keep], VPL_SOURCE,
                           min_distance2=clamp2, time=at, group=group[sc][keep],
                           phase_g=np.abs(g)[keep], bounce=bounce))
    if not more:
        return None
    survive = np.clip(fate.scatter_factor[sc].max(axis=1), 0.0, 1.0)
    alive = (gen.random(len(sc)) < survive) & (survive > 0)
    new_dir = phase_directions(direction[sc][alive], fate.anisotropy[sc][alive],
                               gen.random((int(alive.sum()), 2)))
    moved = (position[alive], new_dir, flux_s[alive] / survive[alive, None], group[sc][alive])
    if time is None:
        return moved + (None, None)
    return moved + (time[sc][alive], t_still[alive])


def trace_vpls(lights: LightPoints, geometry: Geometry, materials: MaterialTable,
               tracer: Tracer, settings: VPLSettings, time_instants: int = 1,
               media=None, accept=None) -> LightPoints:
    """VPLs for the scene's light points (none when paths or bounces is 0).
    With media (volume.tracing.MediaTracer), path segments scatter in them
    and leave volume VPLs (volume/paths.py).

    accept: None, or a function of surface VPLs' (position, normal, RGB
    intensity) returning the factor (N,) each one's intensity is scaled by,
    0 to drop it (lights/importance.py thins VPLs the camera does not see);
    paths continue either way.

    When geometry or lights move, each path is traced at one time instant
    (a moving light point's own, else one of the T in turn, its flux times
    T since each instant gets 1/T of those paths) and its VPLs exist at
    that instant only, except where the path up to the VPL is the same at
    every instant: from a still light, over still surfaces, no segment
    crossed by moving geometry at any instant. The same random numbers
    then trace the same path at every instant, so such a VPL exists
    always, at its flux without the factor T (unbiased: it is what each
    instant's own path would have left), and joins the one cut per pixel
    instead of the per-instant ones."""
    if settings.paths <= 0 or settings.bounces <= 0 or len(lights) == 0 \
            or len(geometry.triangles) == 0:
        return LightPoints.concatenate([])
    centre, radius = scene_sphere(geometry)
    clamp2 = clamp_distance(geometry, settings.clamp) ** 2
    gen = rng(settings.seed + 1013)
    origin, direction, flux, li = emit_rays(lights, settings.paths, centre, radius, gen)
    group = lights.group[li]  # a path's VPLs count in its light's group
    time = still = None
    if time_instants > 1 and ((geometry.tri_time >= 0).any() or (lights.time >= 0).any()):
        time = lights.time[li].copy()
        still = time < 0
        time[still] = gen.permutation(len(time))[still] % time_instants
        flux[still] *= time_instants
    out = []
    for bounce in range(settings.bounces):
        tri, t, u, v = tracer.intersect_light(origin, direction, np.full(len(origin), np.inf),
                                              time)
        hit = tri >= 0
        moving = None  # the scattered paths that continue: (origin, direction, flux, group, time, still)
        if media is not None:
            fate = segment_fates(media, origin, direction, np.where(hit, t, np.inf), time, gen)
            hit &= ~fate.scatter
            flux = flux * np.where(hit[:, None], fate.surface_factor, 1.0)
            sc = np.nonzero(fate.scatter)[0]
            if len(sc):
                moving = _scattered(fate, sc, origin, direction, flux, group, time, still,
                                    tracer, time_instants, clamp2, out, gen,
                                    bounce + 1 < settings.bounces, bounce + 1)
        if not hit.any() and moving is None:
            break
        origin, direction, flux, group = origin[hit], direction[hit], flux[hit], group[hit]
        if time is not None:
            time, still = time[hit], still[hit] & (geometry.tri_time[tri[hit]] < 0)
            seg = np.nonzero(still)[0]
            still[seg] = ~tracer.light_blocked_by_moving(origin[seg], direction[seg],
                                                         t[hit][seg])
        sh = surface_hits(geometry, origin, direction, tri[hit], t[hit], u[hit], v[hit])
        cos_in = np.einsum("ij,ij->i", sh.normal, -direction)
        albedo = materials.shade(sh, geometry, LIGHT_PATH_RAY).lobes.diffuse
        steps = surface_steps(sh.position, sh.geometric_normal)
        intensity = flux * albedo / np.pi
        keep = intensity @ LUMINANCE > 0
        at_surface = sh.position + steps
        if accept is not None:
            rows = np.nonzero(keep)[0]
            scale = accept(at_surface[rows], sh.normal[rows], intensity[rows])
            keep[rows] = scale > 0
            intensity[rows] *= scale[:, None]
        at = -1
        if time is not None:
            at = np.where(still, -1, time)[keep]
            intensity[still] /= time_instants
        out.append(make_points(ORIENTED, at_surface[keep], sh.normal[keep],
                               intensity[keep], VPL_SOURCE, min_distance2=clamp2, time=at,
                               group=group[keep], bounce=bounce + 1))
        if bounce + 1 == settings.bounces:
            break
        # Continue diffusely; Russian roulette on the albedo.
        survive = np.clip(albedo.max(axis=1), 0.0, 1.0)
        alive = gen.random(len(survive)) < survive
        alive &= survive > 0
        n = sh.normal[alive]
        direction = to_frames(cosine_hemisphere(gen.random((int(alive.sum()), 2))), n)
        origin = offset_origins(sh.position[alive], sh.geometric_normal[alive], direction,
                                steps[alive])
        flux = flux[alive] * albedo[alive] / np.maximum(survive[alive, None], 1e-300)
        group = group[alive]
        if time is not None:
            time, still = time[alive], still[alive]
        if moving is not None:
            origin, direction, flux, group = (np.concatenate([a, b]) for a, b in zip(
                (origin, direction, flux, group), moving[:4]))
            if time is not None:
                time, still = np.concatenate([time, moving[4]]), np.concatenate([still, moving[5]])
        if len(origin) == 0:
            break
    return LightPoints.concatenate(out)
