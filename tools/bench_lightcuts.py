"""Lightcuts against the exact sum over the same light points, in one run.

Scenes (core/tests/scenes.py, no bpy): a floor with three boxes under N
random point lights (N = 1k, 10k, 100k), the same with a glossy floor and a
metal box, and with VPLs. For each, the lightcut and the exact render of
the same light points, side by side: average and largest cut, per-pixel
relative error (pixels above the 1e-3 floor), time, and the share of the
lightcut's core time that its shadow rays would take at the raw embreex
rate measured here on this scene (one thread). Then the two tree builders
(build time, cut size, error) and the round-based refinement against the
strict max-heap order on sampled gather points.

Usage: python tools/bench_lightcuts.py [--quick]
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "core", "tests"))
import mdlc_core as m  # noqa: E402
from checks import relative_errors  # noqa: E402
from mdlc_core.cuts.heap import heap_cuts  # noqa: E402
from mdlc_core.cuts.refine import shade_lightcuts  # noqa: E402
from mdlc_core.gather.eye import pixel_sample_positions, trace_eye_samples  # noqa: E402
from mdlc_core.gather.points import shading_points  # noqa: E402
from mdlc_core.lights.tree import build_light_tree  # noqa: E402
from mdlc_core.scene import LUMINANCE  # noqa: E402
from mdlc_core.settings import CutSettings, VPLSettings  # noqa: E402
from scenes import many_lights_scene  # noqa: E402

EPS = CutSettings().error_ratio


def raw_ray_rate(renderer, n=400_000, seed=0) -> float:
    """Single-thread embreex occlusion rays per second on this scene: rays
    from random floor points to random light points."""
    rng = np.random.default_rng(seed)
    lights = renderer.lights
    pick = rng.integers(0, len(lights), n)
    o = np.c_[rng.uniform(-5, 5, (n, 2)), np.full(n, 1e-4)].astype(np.float32)
    target = lights.position[pick]
    d = target - o
    dist = np.linalg.norm(d, axis=1)
    d = (d / dist[:, None]).astype(np.float32)
    t = (dist * 0.999).astype(np.float32)
    scene = renderer.tracer.shadow.static.scene
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        scene.run(o, d, dists=t, query="OCCLUDED")
        best = min(best, time.perf_counter() - t0)
    return n / best


def side_by_side(name, scene, spp, vpl=None):
    out = {}
    for method in ("LIGHTCUTS", "EXACT"):
        settings = m.RenderSettings(method=method, eye_samples=spp,
                                    indirect=vpl or VPLSettings())
        r = m.Renderer(scene, settings)
        t0 = time.perf_counter()
        o = r.render()
        out[method] = (o, time.perf_counter() - t0, r)
    (lc, t_lc, r_lc), (ex, t_ex, _) = out["LIGHTCUTS"], out["EXACT"]
    e = relative_errors(lc, ex)
    s = lc.stats
    rate = raw_ray_rate(r_lc)
    ray_share = s.shadow_rays / rate / max(s.core_seconds["lights_sum"], 1e-9)
    n = s.light_points
    print(f"| {name} | {n:,} | {s.vpls:,} | {s.width}x{s.height}x{spp} | {(s.cut_pairs / max(1, s.gather_points)):.1f} "
          f"({100 * (s.cut_pairs / max(1, s.gather_points)) / n:.2f}%) | {s.max_cut} | {100 * np.median(e):.2f}% | "
          f"{100 * np.quantile(e, 0.99):.2f}% | {100 * (e <= 2 * EPS).mean():.1f}% | "
          f"{t_lc:.2f} | {t_ex:.2f} | {t_ex / t_lc:.1f} | {100 * ray_share:.0f}% |", flush=True)


def builders(counts, spp, size):
    print("| lights | builder | build s | nodes | avg cut | max cut | err p99 vs exact |")
    print("|---|---|---|---|---|---|---|")
    for count in counts:
        scene = many_lights_scene(count, *size)
        exact = m.render(scene, m.RenderSettings(method="EXACT", eye_samples=spp))
        for builder in ("agglomerative", "morton"):
            r = m.Renderer(scene, m.RenderSettings(method="LIGHTCUTS", eye_samples=spp,
                                                   tree_builder=builder))
            t0 = time.perf_counter()
            build_light_tree(r.lights, builder)
            t_build = time.perf_counter() - t0
            o = r.render()
            e = relative_errors(o, exact)
            print(f"| {count:,} | {builder} | {t_build:.2f} | {len(r.tree):,} | "
                  f"{o.stats.cut_pairs / max(1, o.stats.gather_points):.1f} | {o.stats.max_cut} | "
                  f"{100 * np.quantile(e, 0.99):.2f}% |", flush=True)


def rounds_vs_heap(count, samples):
    scene = many_lights_scene(count, 32, 24)
    r = m.Renderer(scene, m.RenderSettings(eye_samples=4))
    cam = scene.camera
    px, py = np.meshgrid(np.arange(cam.width), np.arange(cam.height))
    x, y, slot, w = pixel_sample_positions(px.ravel(), py.ravel(), 4, r.filter, 0)
    s = trace_eye_samples(r.camera, r.geometry, r.materials, r.tracer, x, y, slot, w)
    lit = s.hit
    points = shading_points(s, lit, np.arange(lit.sum()))
    floor = s.weight[lit] * 1e-3
    settings = CutSettings(max_cut=1000)
    t0 = time.perf_counter()
    rounds = shade_lightcuts(points, floor, r.lights, r.tree, r.node_bounds, r.tracer, settings)
    t_rounds = time.perf_counter() - t0
    which = np.random.default_rng(0).choice(len(points), samples, replace=False)
    t0 = time.perf_counter()
    heap, sizes = heap_cuts(points, floor, r.lights, r.tree, r.node_bounds, r.tracer, settings,
                            which)
    t_heap = time.perf_counter() - t0
    lr, lh = rounds.radiance[which] @ LUMINANCE, heap @ LUMINANCE
    print(f"{count:,} lights, {samples} sampled gather points of {len(points):,}: "
          f"cut rounds {rounds.cut_size[which].mean():.1f} vs strict heap {sizes.mean():.1f} "
          f"(ratio {rounds.cut_size[which].mean() / sizes.mean():.3f}); radiance differs by "
          f"{100 * np.median(np.abs(lr - lh) / np.maximum(lh, 1e-12)):.2f}% (median); time per "
          f"gather point: rounds {1e6 * t_rounds / len(points):.0f} us (all {len(points):,}), "
          f"heap in Python {1e6 * t_heap / samples:.0f} us")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    q = args.quick
    c = CutSettings()
    print(f"error_ratio {c.error_ratio}, max_cut {c.max_cut} pairs per gather point, floor "
          f"{c.floor}, {m.parallel.THREADS} threads; the rounds-against-heap line at "
          f"max_cut 1000\n")
    print("| scene | light points | VPLs | pixels x spp | avg cut | max cut | err p50 | err p99 | "
          "pixels <= 2x ratio | lightcuts s | exact s | speed-up | rays / lightcut time |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    side_by_side("points", many_lights_scene(1000, 32, 24), 16)
    side_by_side("points", many_lights_scene(10000, 32, 24), 4 if q else 16)
    if not q:
        side_by_side("points", many_lights_scene(100000, 16, 12), 16)
    side_by_side("glossy", many_lights_scene(10000, 24, 18, glossy=True), 4 if q else 16)
    side_by_side("points + VPLs", many_lights_scene(1000, 24, 18), 4 if q else 16,
                 VPLSettings(paths=4000, bounces=3))
    print()
    builders([10000] if q else [10000, 100000], 4, (24, 18))
    print()
    rounds_vs_heap(10000, 40 if q else 150)


if __name__ == "__main__":
    main()
