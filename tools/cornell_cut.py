"""The Cornell boxes of ../shared/scenes (4 diffuse bounces): how far the
cut at the add-on's error ratio is from the exact sum over the same light
and gather points, against Cycles.

Per box and render: mean relative error away from edges and over all
pixels (harness.relative_error), energy (total RGB) and energy per channel
over Cycles', wall seconds. Renders: MDLC at the add-on's defaults, at
error ratio 0.005 (max cut 50,000), and with --exact the EXACT sum over the
same points (minutes). Reference: Cycles seed 0 at 16,384 (OBJ) and 4,096
(USD) samples, cached by tools/reference_cache.py.

    python tools/cornell_cut.py [--size N] [--boxes obj usd] [--exact]
"""
import argparse
import inspect
import os
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [REPO, os.path.join(REPO, "blender_tests"), os.path.join(REPO, "core"),
                os.path.join(REPO, "tools")]


import bpy  # noqa: E402
import harness  # noqa: E402
import reference_cache  # noqa: E402

BOUNCES = 4
BOXES = {"obj": (harness.open_cornell_obj, 16384), "usd": (harness.open_cornell_usd, 4096)}


def reference(name, size):
    load, spp = BOXES[name]
    parts = ("cornell", name, size, spp, BOUNCES, bpy.app.version_string,
             inspect.getsource(load), inspect.getsource(harness._cornell_common),
             inspect.getsource(harness.render_cycles))
    return reference_cache.cached(
        f"cornell_{name}_", parts,
        lambda: harness.render_cycles(load((size, size)), spp, seed=0,
                                      bounces=BOUNCES)["Combined"][..., :3])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=32)
    ap.add_argument("--boxes", nargs="+", default=sorted(BOXES), choices=sorted(BOXES))
    ap.add_argument("--exact", action="store_true", help="add the EXACT sum (slow)")
    args = ap.parse_args(argv)
    runs = [("defaults", {}), ("error ratio 0.005", dict(error_ratio=0.005, max_cut=50000))]
    if args.exact:
        runs.append(("exact", dict(method="EXACT")))
    print("| box | render | away from edges | everywhere | energy | R, G, B | s |")
    print("|---|---|---|---|---|---|---|")
    for name in args.boxes:
        ref = reference(name, args.size)
        for label, changed in runs:
            settings = dict(harness.addon_defaults(), indirect_bounces=BOUNCES, method="MDLC")
            settings.update(changed)
            scene = BOXES[name][0]((args.size, args.size))
            t0 = time.perf_counter()
            ours = harness.render_mdlc(scene, **settings)["Combined"][..., :3]
            t = time.perf_counter() - t0
            channels = ours.sum(axis=(0, 1)) / ref.sum(axis=(0, 1))
            print(f"| {name} | {label} | {100 * harness.relative_error(ours, ref, edge_contrast=3.0):.2f}% "
                  f"| {100 * harness.relative_error(ours, ref):.2f}% | {ours.sum() / ref.sum():.4f} "
                  f"| {', '.join(f'{c:.4f}' for c in channels)} | {t:.1f} |", flush=True)


if __name__ == "__main__":
    main()
