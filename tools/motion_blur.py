"""Motion blur against Cycles and what it costs, on the scenes of
blender_tests/motion_scenes.py (the shared motion scenes and a fast cube of
our own) plus the bundled showcase with motion blur on and nothing moving.

Per scene, in one run: MDLC with motion blur on and off (wall seconds of
the whole render, export included; triangles placed in the ray scenes),
Cycles with it on at the same eye samples, and the errors of both against
Cycles at 4096 samples (cached under out/reference_cache/), over the image
and inside the blurred region (where the blurred and sharp references
differ). Direct light and the scene's diffuse bounces as given in SCENES.

Then convergence, on the shared motion scenes at a small size: MDLC and
Cycles at many samples against Cycles at 4x as many, so that the
reference's own noise (which dominates a lone object's faint filter tails
at 4096 samples) no longer hides what MDLC converges to.

Writes docs/motion_blur.md and docs/images/motion_blur.png.

    tools/motion_blur.sh [--size W H] [--samples N] [--converge-size W H]
                         [--converge-samples N]
"""
import argparse
import inspect
import os
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [REPO, os.path.join(REPO, "blender_tests"), os.path.join(REPO, "core"),
                os.path.join(REPO, "tools")]

import numpy as np  # noqa: E402

import bpy  # noqa: E402
import harness  # noqa: E402
import motion_scenes  # noqa: E402
import provenance  # noqa: E402
from pictures import comparison_strips  # noqa: E402
import reference_cache  # noqa: E402
from addon.engine import last_render  # noqa: E402

REFERENCE_SPP = 4096


def showcase(res):
    scene = harness.open_blend(os.path.join(REPO, "scenes", "showcase.blend"), res)
    scene.render.use_motion_blur = True
    return scene


# name: (builder, diffuse bounces, whether anything moves)
SCENES = {**{k: (b, 0, True) for k, b in motion_scenes.SCENES.items()},
          "fast cube, indirect light": (motion_scenes.fast_cube, 2, True),
          "showcase, nothing moves": (showcase, 0, False)}


def cycles(name, build, res, spp, seed, bounces, blur=True, cache=True):
    """Cycles' Combined and seconds; cached (seconds None) when `cache`."""
    def render():
        scene = build(res)
        scene.render.use_motion_blur = blur
        return harness.render_cycles(scene, spp, seed=seed, bounces=bounces)["Combined"]

    if cache:
        parts = (name, tuple(res), spp, seed, bounces, blur, bpy.app.version_string,
                 inspect.getsource(build), inspect.getsource(motion_scenes),
                 inspect.getsource(harness))
        return reference_cache.cached("motion_", parts, render), None
    t0 = time.perf_counter()
    img = render()
    return img, time.perf_counter() - t0


def mdlc(build, res, samples, bounces, blur):
    """MDLC's Combined, wall seconds and triangles in the ray scenes."""
    scene = build(res)
    scene.render.use_motion_blur = blur
    settings = dict(eye_samples=samples, indirect_bounces=max(bounces, 1))
    if bounces:
        settings["indirect_paths"] = harness.addon_defaults()["indirect_paths"]
    harness.render_mdlc(scene, **settings)  # warm: the first render of a scene
    t0 = time.perf_counter()
    img = harness.render_mdlc(scene, **settings)["Combined"]
    seconds = time.perf_counter() - t0
    return img, seconds, last_render["stats"].triangles


def measure(name, build, bounces, moves, res, samples):
    ref, _ = cycles(name, build, res, REFERENCE_SPP, 7, bounces)
    sharp_ref, _ = cycles(name, build, res, 1024, 8, bounces, blur=False)
    region = motion_scenes.blurred_region(ref, sharp_ref)
    ours, t_blur, tris_blur = mdlc(build, res, samples, bounces, True)
    _, t_sharp, tris_sharp = mdlc(build, res, samples, bounces, False)
    theirs, t_cycles = cycles(name, build, res, samples, 1, bounces, cache=False)
    row = dict(name=name, bounces=bounces, region=float(region.mean()), t_blur=t_blur,
               t_sharp=t_sharp, t_cycles=t_cycles, tris_blur=tris_blur, tris_sharp=tris_sharp,
               err=harness.relative_error(ours, ref), err_cycles=harness.relative_error(theirs, ref),
               images=(ref, ours, theirs))
    # Where nothing moves the references differ by their noise only.
    row["err_region"] = harness.region_error(ours, ref, region) if moves else None
    row["err_region_cycles"] = harness.region_error(theirs, ref, region) if moves else None
    if not moves:
        row["region"] = 0.0
    return row


def converge(name, build, res, samples):
    """MDLC and Cycles at `samples` against Cycles at 4 x samples (cached),
    over the image and the blurred region."""
    ref, _ = cycles(name, build, res, 4 * samples, 7, 0)
    sharp_ref, _ = cycles(name, build, res, 1024, 8, 0, blur=False)
    region = motion_scenes.blurred_region(ref, sharp_ref)
    theirs, _ = cycles(name, build, res, samples, 1, 0)
    ours, t_ours, _ = mdlc(build, res, samples, 0, True)
    return dict(name=name, region=float(region.mean()), t=t_ours,
                err=harness.relative_error(ours, ref),
                err_region=harness.region_error(ours, ref, region),
                err_cycles=harness.relative_error(theirs, ref),
                err_region_cycles=harness.region_error(theirs, ref, region))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, nargs=2, default=(160, 90), help="pixels")
    ap.add_argument("--samples", type=int, default=256, help="eye samples per pixel")
    ap.add_argument("--converge-size", type=int, nargs=2, default=(64, 36), help="pixels")
    ap.add_argument("--converge-samples", type=int, default=4096,
                    help="samples per pixel of both engines; the reference has 4x")
    args = ap.parse_args(argv)
    res = tuple(args.size)
    rows = [measure(name, *spec, res, args.samples) for name, spec in SCENES.items()]
    shared = [k for k in motion_scenes.SCENES if "(ours)" not in k]
    conv = [converge(name, motion_scenes.SCENES[name], tuple(args.converge_size),
                     args.converge_samples) for name in shared]
    images = os.path.join(REPO, "docs", "images")
    os.makedirs(images, exist_ok=True)
    # Cycles reference, MDLC, Cycles at MDLC's samples, per scene with motion.
    comparison_strips([r["images"] for r in rows if r["err_region"] is not None],
                      os.path.join(images, "motion_blur.png"))
    instants = harness.addon_defaults()["motion_instants"]

    def pct(v):
        return "" if v is None else f"{100 * v:.2f}%"

    lines = ["# Motion blur against Cycles", "",
             f"{provenance.written_by('tools/motion_blur.sh', argv)}, {res[0]}x{res[1]} pixels, "
             f"{args.samples} eye samples per pixel (MDLC) and samples per pixel (Cycles), "
             f"{instants} motion instants (the default). Reference: Cycles at {REFERENCE_SPP} "
             "samples with motion blur. Error: mean absolute relative error over pixels above 1% "
             "of the image mean; region: the pixels where the blurred and sharp references "
             "differ by more than 5% of the image mean. Time: wall seconds of the whole render "
             "(export included), all in this run.", "",
             "![Cycles reference, MDLC, Cycles at the same samples](images/motion_blur.png)", "",
             "Left to right: Cycles reference, MDLC, Cycles at MDLC's samples; rows in the "
             "order of the table (scenes with motion).", "",
             "| scene | bounces | region | MDLC error | in region | Cycles error | in region "
             "| MDLC s, blur | MDLC s, no blur | ratio | Cycles s | triangles, blur / none |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['name']} | {r['bounces']} | {100 * r['region']:.1f}% | {pct(r['err'])} | "
            f"{pct(r['err_region'])} | {pct(r['err_cycles'])} | {pct(r['err_region_cycles'])} | "
            f"{r['t_blur']:.2f} | {r['t_sharp']:.2f} | {r['t_blur'] / r['t_sharp']:.2f} | "
            f"{r['t_cycles']:.2f} | {r['tris_blur']:,} / {r['tris_sharp']:,} |")
    lines += ["", "The triangles placed with motion blur are the still ones once plus each "
              "moving or deforming object's once per instant; a scene where nothing moves "
              "places the same triangles as without motion blur.", "",
              "## Convergence", "",
              f"The shared scenes at {args.converge_size[0]}x{args.converge_size[1]} pixels: "
              f"MDLC and Cycles at {args.converge_samples} samples per pixel against Cycles at "
              f"{4 * args.converge_samples} (same run, same error measure). At 4096 reference "
              "samples a lone object's faint filter tails are still noisy in the reference "
              "itself; at 4x the samples of both engines the comparison shows where MDLC "
              "converges.", "",
              "| scene | region | MDLC error | in region | Cycles error | in region | MDLC s |",
              "|---|---|---|---|---|---|---|"]
    for r in conv:
        lines.append(f"| {r['name']} | {100 * r['region']:.1f}% | {pct(r['err'])} | "
                     f"{pct(r['err_region'])} | {pct(r['err_cycles'])} | "
                     f"{pct(r['err_region_cycles'])} | {r['t']:.2f} |")
    lines.append("")
    provenance.write_doc("motion_blur.md", lines)


if __name__ == "__main__":
    main()
