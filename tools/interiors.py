"""Interiors lit through a window (scenes/interiors.py: the sun room, and
the sky room with its glossy floor), 4 diffuse bounces: MDLC's indirect
light against a converged Cycles reference, and Cycles' own sample sweep,
all timed in one run.

Reference: Cycles at --ref-spp samples (seed 7), cached on disk by
tools/reference_cache.py under a key of the scene's source, size,
samples and Blender version. Per render: wall time of
bpy.ops.render.render (export included); relative RMSE (harness.relative_rmse:
RMS of the difference over the reference's mean); mean relative error over
pixels above 1% of the mean; blotch share (harness.blotch_share: pixels
brighter than 2x the reference, itself and its 3x3 mean); energy (total
RGB over the reference's).

Writes docs/interiors.md and docs/images/interiors_*.png.

    tools/interiors.sh [--size W H] [--ref-spp N] [--scenes sun sky] [--quick]
"""
import argparse
import inspect
import os
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(REPO, "blender_tests"), os.path.join(REPO, "core"),
                os.path.join(REPO, "scenes"), os.path.join(REPO, "tools")]

import numpy as np  # noqa: E402

import bpy  # noqa: E402
import harness  # noqa: E402
import interiors  # noqa: E402
import provenance  # noqa: E402
import reference_cache  # noqa: E402

BOUNCES = 4
SCENES = {"sun": ("sun room (sun through a window, diffuse)", interiors.sun_room),
          "sky": ("sky room (forest.exr through a window, glossy floor)", interiors.sky_room)}


def build(name, res):
    return SCENES[name][1](harness.factory_scene(res))


def reference(name, res, spp):
    """Cycles at spp samples, seed 7 (RGB, cached)."""
    parts = ("interiors", name, tuple(res), spp, BOUNCES, bpy.app.version_string,
             inspect.getsource(interiors), inspect.getsource(harness.render_cycles))

    def compute():
        scene = build(name, res)
        return harness.render_cycles(scene, spp, seed=7, bounces=BOUNCES)["Combined"][..., :3]
    return reference_cache.cached(f"interior_{name}_", parts, compute)


def metrics(img, ref):
    rgb = img[..., :3]
    return dict(rmse=harness.relative_rmse(rgb, ref), error=harness.relative_error(rgb, ref),
                blotches=harness.blotch_share(rgb, ref), energy=harness.energy_ratio(rgb, ref))


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, nargs=2, default=(160, 120))
    ap.add_argument("--ref-spp", type=int, default=16384)
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    ap.add_argument("--reference-only", action="store_true",
                    help="compute (or check) the cached references and stop")
    args = ap.parse_args(argv)
    res = tuple(args.size)
    for name in args.scenes:
        t0 = time.perf_counter()
        ref = reference(name, res, args.ref_spp)
        print(f"{name}: reference {args.ref_spp} spp, mean {ref.mean():.4f}, "
              f"{time.perf_counter() - t0:.1f} s", flush=True)
    if args.reference_only:
        return


if __name__ == "__main__":
    main()
