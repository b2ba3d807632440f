"""Denoising against converged Cycles at equal time: MDLC renders two
scenes at its defaults and at cheaper settings with Denoise on; each
render gives the image as rendered (Noisy Image) and denoised, and its
time with and without the denoiser. Error: mean absolute relative error
against Cycles at 4096 samples (tools/defaults_sweep.py's cached
references), over every pixel; time: wall seconds of the render, export
included, all in this run.

Writes docs/denoise.md.

    tools/denoise_compare.sh [--size W H]
"""
import argparse
import os
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [REPO, os.path.join(REPO, "blender_tests"), os.path.join(REPO, "core"),
                os.path.join(REPO, "tools")]

import defaults_sweep  # noqa: E402
import harness  # noqa: E402
import provenance  # noqa: E402
from addon.engine import last_render  # noqa: E402

# The scenes (defaults_sweep.SCENES indices) and the settings tried: the
# defaults, then cheaper ones that denoising might make good enough.
SCENES = (2, 4)
SETTINGS = (("defaults", {}), ("4 eye samples", dict(eye_samples=4)),
            ("1 eye sample", dict(eye_samples=1)),
            ("4 eye samples, 25,000 paths", dict(eye_samples=4, indirect_paths=25000)))


def compare(index, res):
    name, build, bounces = defaults_sweep.SCENES[index]
    ref = defaults_sweep.reference(name, build, res, bounces)
    scene = build(res)
    defaults = harness.addon_defaults()
    rows = []
    for k, (label, changes) in enumerate([SETTINGS[0], *SETTINGS]):
        settings = dict(defaults, indirect_bounces=bounces, method="MDLC",
                        use_denoising=True, **changes)
        t0 = time.perf_counter()
        out = harness.render_mdlc(scene, **settings)
        total = time.perf_counter() - t0
        if not last_render["denoised"]:
            sys.exit(f"not denoised: {last_render['warnings']}")
        if k == 0:
            continue  # the first render of a scene warms caches: timed again
        denoise = last_render["stats"].seconds["denoise"]
        rows.append((label, total - denoise, harness.relative_error(out["Noisy Image"], ref),
                     total, harness.relative_error(out["Combined"], ref)))
    return name, rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--size", type=int, nargs=2, default=(240, 135))
    args = ap.parse_args(argv)
    lines = ["# Denoising against converged Cycles", "",
             f"{provenance.written_by('tools/denoise_compare.sh')}, {args.size[0]}x"
             f"{args.size[1]} pixels. Denoise (Sampling > Denoise) runs Blender's "
             "OpenImageDenoise on MDLC's image, guided by its Diffuse Color and Normal "
             "passes. Error: mean absolute relative error against Cycles at 4096 samples "
             "(the same diffuse bounces, no caustics) over every pixel; time: wall seconds "
             "of the render, export included, without and with the denoiser, all in this "
             "run.", ""]
    for index in SCENES:
        name, rows = compare(index, tuple(args.size))
        lines += [f"## {name}", "", "| settings | time | error | time, denoised | "
                  "error, denoised |", "|---|---|---|---|---|"]
        lines += [f"| {label} | {t:.2f} s | {100 * e:.2f}% | {td:.2f} s | {100 * ed:.2f}% |"
                  for label, t, e, td, ed in rows]
        lines.append("")
    provenance.write_doc("denoise.md", lines)


if __name__ == "__main__":
    main()
