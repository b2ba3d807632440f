"""The bias of the VPL clamp, measured.

1. The integrating sphere (core/tests/scenes.py): a point light at the
   centre of a closed diffuse sphere, albedo 0.5, where bounce k adds 0.5^k
   of the direct light: the rendered total against the closed form for
   each clamp (exact sum, 20,000 paths, 4 bounces).
2. A corner (floor, wall, pillar; core/tests/scenes.py): energy
   and per-pixel change against a clamp of 0.001 of the half-diagonal, and
   the brightest pixel (the splotches the clamp removes).

Usage: python tools/bench_vpl_clamp.py [--quick]
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "core", "tests"))
import mdlc_core as m  # noqa: E402
from mdlc_core.scene import LUMINANCE  # noqa: E402
from mdlc_core.settings import VPLSettings  # noqa: E402
from scenes import corner_scene, integrating_sphere  # noqa: E402

CLAMPS = (0.001, 0.01, 0.05, 0.1, 0.2)


def render(scene, paths, clamp, spp=4, bounces=4):
    return m.render(scene, m.RenderSettings(method="EXACT", eye_samples=spp,
                                            indirect=VPLSettings(paths=paths, bounces=bounces,
                                                                 clamp=clamp)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    paths = 5000 if args.quick else 20000
    sphere = integrating_sphere(0.5)
    direct = render(sphere, 0, 0.05).combined[..., :3].mean()
    expect = sum(0.5 ** k for k in range(5))
    print(f"Integrating sphere, albedo 0.5, {paths:,} paths, 4 bounces: total / direct "
          f"(closed form {expect:.4f})\n")
    print("| clamp (x half-diagonal) | total / direct | bias |")
    print("|---|---|---|")
    for c in CLAMPS:
        ratio = render(sphere, paths, c).combined[..., :3].mean() / direct
        print(f"| {c} | {ratio:.4f} | {100 * (ratio / expect - 1):+.2f}% |")
    corner = corner_scene()
    ref = render(corner, paths, CLAMPS[0], spp=8).combined[..., :3] @ LUMINANCE
    print(f"\nCorner scene, {paths:,} paths, 4 bounces, against clamp {CLAMPS[0]}:\n")
    print("| clamp | energy | pixels changed > 2% | brightest pixel / reference's |")
    print("|---|---|---|---|")
    for c in CLAMPS[1:]:
        img = render(corner, paths, c, spp=8).combined[..., :3] @ LUMINANCE
        change = np.abs(img - ref) / np.maximum(ref, 1e-6)
        print(f"| {c} | {img.sum() / ref.sum():.4f} | {100 * (change > 0.02).mean():.1f}% | "
              f"{img.max() / ref.max():.3f} |")


if __name__ == "__main__":
    main()
