"""Multidimensional lightcuts against Lightcuts and the exact sum, in one run.

Scenes (core/tests/scenes.py, no bpy): a floor with three boxes under N
random point lights, diffuse or with a glossy floor and a metal box.

1. Accuracy at 16 eye samples: MDLC (one cut per pixel through the product
   of its gather tree and the light tree) and Lightcuts (one cut per gather
   point) against the exact sum over the same gather and light points: the
   share of pixels within 2 x error_ratio, the 99th percentile of the
   relative error, cut pairs, shadow rays and pairs per pixel, and time.
2. Scaling with eye samples (the seed's "image time vs gather points"):
   1, 16, 64 and 256 samples per pixel, MDLC and Lightcuts side by side,
   on the still scene (pixel area only), with depth of field (pixel area x
   lens) and with motion (pixel area x time, as many instants as samples:
   a box and a light sliding across the shutter); writes
   docs/images/mdlc_scaling.png.

Every time is wall time of the render (tree building included) on this
machine; ratios are taken within the run.

Usage: python tools/bench_mdlc.py [--quick] [--plot PATH]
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
from mdlc_core.settings import CutSettings  # noqa: E402
from scenes import many_lights_scene  # noqa: E402
from test_mdlc import dof_scene, moving_scene  # noqa: E402

REPO = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
EPS = CutSettings().error_ratio


def timed_render(scene, method, spp):
    t0 = time.perf_counter()
    out = m.render(scene, m.RenderSettings(method=method, eye_samples=spp))
    return out, time.perf_counter() - t0


def accuracy(quick):
    size = (24, 18) if quick else (32, 24)
    cases = [("1,000 point lights", 1000, False), ("10,000 point lights", 10000, False),
             ("10,000 lights, glossy", 10000, True)]
    if quick:
        cases = cases[:2]
    print(f"Error ratio {EPS}; {size[0]}x{size[1]} pixels, 16 eye samples (anti-aliasing "
          "only), relative error per pixel against the exact sum of the same pairs.\n")
    print("| scene | method | pairs / px | cut / px | shadow rays / px | within 2x ratio | "
          "p99 error | time s | exact s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, count, glossy in cases:
        scene = many_lights_scene(count, *size, glossy=glossy)
        exact, t_exact = timed_render(scene, "EXACT", 16)
        for method in ("LIGHTCUTS", "MDLC"):
            out, t = timed_render(scene, method, 16)
            e = relative_errors(out, exact)
            s = out.stats
            print(f"| {name} | {method} | {s.pairs_per_pixel:,.0f} | {s.cut_per_pixel:.0f} | "
                  f"{s.per_pixel(s.shadow_rays):.0f} | {100 * (e <= 2 * EPS).mean():.1f}% | "
                  f"{100 * np.quantile(e, 0.99):.2f}% | {t:.2f} | {t_exact:.2f} |", flush=True)


def scaling(quick, plot_path):
    size = (24, 18) if quick else (32, 24)
    samples = (1, 16, 64) if quick else (1, 16, 64, 256)
    cases = {"still": lambda spp: many_lights_scene(10000, *size),
             "depth of field": lambda spp: dof_scene(10000, *size),
             "motion": lambda spp: moving_scene(10000, *size, instants=spp, move_light=True)}
    print(f"\n10,000 point lights, {size[0]}x{size[1]} pixels, error ratio {EPS}; motion: "
          "as many time instants as eye samples.\n")
    print("| scene | eye samples | method | pairs / px | cut / px | shadow rays / px | "
          "time s | time / time at 1 sample |")
    print("|---|---|---|---|---|---|---|---|")
    rows = {}
    for case, build in cases.items():
        for spp in samples:
            methods = ("LIGHTCUTS", "MDLC") if case == "still" else ("MDLC",)
            for method in methods:
                out, t = timed_render(build(spp), method, spp)
                s = out.stats
                rows.setdefault((case, method), []).append((spp, s.cut_per_pixel, t))
                base = rows[case, method][0][2]
                print(f"| {case} | {spp} | {method} | {s.pairs_per_pixel:,.0f} | "
                      f"{s.cut_per_pixel:.0f} | {s.per_pixel(s.shadow_rays):.0f} | {t:.2f} | "
                      f"{t / base:.2f} |", flush=True)
    print()
    for (case, method), r in rows.items():
        print(f"- {case}, {method}: {r[-1][0]} samples per pixel cost {r[-1][2] / r[0][2]:.1f}x "
              f"the time of 1 sample ({r[-1][0]}x the gather points); cut "
              f"{r[0][1]:.0f} -> {r[-1][1]:.0f} pairs per pixel.")
    mdlc, lc = rows["still", "MDLC"], rows["still", "LIGHTCUTS"]
    print("- MDLC's speed-up over Lightcuts at equal samples (still scene, Lightcuts' time / "
          "MDLC's): " + ", ".join(f"{a[0]} spp {b[2] / a[2]:.1f}x" for a, b in zip(mdlc, lc))
          + ".")
    if plot_path:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
        for (case, method), r in rows.items():
            r = np.array(r)
            style = "s--" if method == "LIGHTCUTS" else "o-"
            label = f"{'Lightcuts' if method == 'LIGHTCUTS' else method} ({case})"
            axes[0].plot(r[:, 0], r[:, 2], style, label=label)
            axes[1].plot(r[:, 0], r[:, 1], style, label=label)
        for ax, label in zip(axes, ("render time (s)", "cut pairs per pixel")):
            ax.set_xscale("log", base=2)
            ax.set_yscale("log")
            ax.set_xlabel("eye samples (gather points) per pixel")
            ax.set_ylabel(label)
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
        fig.suptitle("10,000 point lights: cost against gather points per pixel")
        fig.tight_layout()
        fig.savefig(plot_path, dpi=110)
        print(f"\n![scaling]({os.path.relpath(plot_path, os.path.join(REPO, 'docs'))})")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--plot", default=os.path.join(REPO, "docs", "images", "mdlc_scaling.png"))
    args = ap.parse_args(argv)
    accuracy(args.quick)
    scaling(args.quick, args.plot)


if __name__ == "__main__":
    main()
