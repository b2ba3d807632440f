"""Lightcuts against the exact sum over the same light points, in one run.

Scenes (core/tests/scenes.py, no bpy): a floor with three boxes under N
random point lights (N = 1k, 10k, 100k), the same with a glossy floor and a
metal box, and with VPLs. For each, the lightcut and the exact render of
the same light points, side by side: average and largest cut, per-pixel
relative error (pixels above the 1e-3 floor), time, and the share of the
lightcut's core time that its shadow rays would take at the raw embreex
rate measured here on this scene (one thread). Then the two tree builders
(build time, cut size, error).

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
from mdlc_core.lights.tree import build_light_tree  # noqa: E402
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    q = args.quick
    c = CutSettings()
    print(f"error_ratio {c.error_ratio}, max_cut {c.max_cut} pairs per gather point, floor "
          f"{c.floor}, {m.parallel.THREADS} threads\n")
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


if __name__ == "__main__":
    main()
