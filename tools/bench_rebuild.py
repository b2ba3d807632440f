"""What a transform edit costs to prepare: a floor and N spheres of 20,480
triangles (N = 50: 1,024,002 triangles) under a sun and an area light,
prepared once, then again after one sphere moved (PreparedScene with the
previous preparation and changed={"geometry"}, as the viewport and
Persistent Data do). Prints the best of three re-preparations per stage
(ms), without and with indirect light.

Usage: python tools/bench_rebuild.py [--spheres N]
"""
from __future__ import annotations

import argparse
import os
import sys
from dataclasses import replace

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "core", "tests"))

import mdlc_core as m  # noqa: E402
from mdlc_core.renderer.prepared import PreparedScene  # noqa: E402
from mdlc_core.settings import VPLSettings  # noqa: E402
from scenes import icosphere, look_at, plane, translate  # noqa: E402


def spheres_scene(count: int) -> m.Scene:
    sc = m.Scene(camera=m.Camera(matrix=look_at((0, -30, 12), (0, 0, 0)), width=160, height=90))
    sc.meshes += [plane(60.0), icosphere(5, 0.8)]
    sc.materials.append(m.Material("white", np.full(3, 0.8, np.float32)))
    sc.instances.append(m.Instance(0, np.eye(4), np.array([0])))
    for i in range(count):
        sc.instances.append(m.Instance(1, translate(i % 10 * 2.0 - 9, i // 10 * 2.0 - 5, 1),
                                       np.array([0])))
    sc.lights.append(m.Light("sun", "SUN", np.ones(3), 3.0, look_at((1, -1, 2), (0, 0, 0))))
    sc.lights.append(m.Light("panel", "AREA", np.ones(3), 500.0, translate(0, 0, 8), size=2.0))
    return sc


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spheres", type=int, default=50)
    args = ap.parse_args()
    sc = spheres_scene(args.spheres)
    moved = replace(sc, instances=sc.instances[:-1] + [
        replace(sc.instances[-1], matrix=translate(30, 30, 1))])
    print("| indirect paths | triangles | light points | stage | first preparation, ms "
          "| after one sphere moved, ms |")
    print("|---|---|---|---|---|---|")
    for paths in (0, 20000):
        settings = m.RenderSettings(indirect=VPLSettings(paths=paths, bounces=2))
        first = PreparedScene(sc, settings)
        best: dict = {}
        for _ in range(3):
            again = PreparedScene(moved, settings, previous=first, changed={"geometry"})
            for stage, seconds in again.stats.seconds.items():
                best[stage] = min(best.get(stage, np.inf), seconds)
        for stage, seconds in best.items():
            print(f"| {paths:,} | {again.stats.triangles:,} | {again.stats.light_points:,} "
                  f"| {stage} | {1000 * first.stats.seconds[stage]:.0f} | {1000 * seconds:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
