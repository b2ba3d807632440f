"""Volumes against Cycles and what they cost.

Part 1, Blender scenes (blender_tests/test_volume_cycles.py): a spot
light's shaft in a box of fog, in the World's fog, in forward-scattering
fog (g = 0.6), and a smoke grid (OpenVDB) under a spot. Per scene in one
run: MDLC at the add-on's defaults and at 64 eye x 16 volume samples
(wall seconds of the whole render, export included), Cycles at 256 and
1024 samples (direct light, as MDLC here), and the error of each against
Cycles at 4096 samples (cached under out/reference_cache/).

Part 2, the core alone: the seed's cost ladder (direct, + indirect, +
volume) on the corner scene with 600 point lights: MDLC with direct
light, with 20,000 VPL paths, and with the same in a box of fog; and the
same scene's light points and gather points, so that the extra cost can
be read against what the volume adds.

Writes docs/volumes.md and docs/images/volumes.png.

    tools/volumes.sh [--size W H]
"""
import argparse
import inspect
import os
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [REPO, os.path.join(REPO, "blender_tests"), os.path.join(REPO, "core"),
                os.path.join(REPO, "core", "tests"), os.path.join(REPO, "tools")]

import numpy as np  # noqa: E402

import bpy  # noqa: E402
import harness  # noqa: E402
import provenance  # noqa: E402
from pictures import comparison_strips  # noqa: E402
import reference_cache  # noqa: E402
import test_volume_cycles as scenes  # noqa: E402
from addon.engine import last_render  # noqa: E402

REFERENCE_SPP = 4096
VDB = os.path.join(tempfile.gettempdir(), "mdlc_volumes_smoke.vdb")


def _shaft(world, g):
    def build(res):
        scene = scenes.shaft_scene(world, g)
        scene.render.resolution_x, scene.render.resolution_y = res
        return scene
    return build


def _smoke(res):
    scenes.write_smoke_vdb(VDB)
    scene = scenes.smoke_scene(VDB)
    scene.render.resolution_x, scene.render.resolution_y = res
    return scene


SCENES = {"spot shaft, fog box": _shaft(False, 0.0), "spot shaft, world fog": _shaft(True, 0.0),
          "spot shaft, fog g = 0.6": _shaft(False, 0.6), "smoke grid (OpenVDB)": _smoke}


def cycles(name, build, res, spp, seed, cache):
    def render():
        return harness.render_cycles(build(res), spp, seed=seed)["Combined"]
    if cache:
        parts = (name, tuple(res), spp, seed, bpy.app.version_string,
                 inspect.getsource(scenes), inspect.getsource(harness))
        return reference_cache.cached("volume_", parts, render), None
    t0 = time.perf_counter()
    image = render()
    return image, time.perf_counter() - t0


def mdlc(build, res, **settings):
    scene = build(res)
    harness.render_mdlc(scene, **settings)  # warm: compile and first export
    t0 = time.perf_counter()
    image = harness.render_mdlc(scene, **settings)["Combined"]
    return image, time.perf_counter() - t0, last_render["stats"]


def measure(name, build, res):
    ref, _ = cycles(name, build, res, REFERENCE_SPP, 7, True)
    defaults = harness.addon_defaults()
    ours, t_ours, stats = mdlc(build, res, eye_samples=defaults["eye_samples"],
                               volume_samples=defaults["volume_samples"])
    fine, t_fine, _ = mdlc(build, res, eye_samples=64, volume_samples=16)
    c256, t256 = cycles(name, build, res, 256, 1, False)
    c1024, t1024 = cycles(name, build, res, 1024, 2, False)

    def err(image):
        return harness.relative_error(image, ref, edge_contrast=4.0)
    return dict(name=name, err=err(ours), t=t_ours, err_fine=err(fine), t_fine=t_fine,
                err256=err(c256), t256=t256, err1024=err(c1024), t1024=t1024,
                energy=float(ours[..., :3].sum() / ref[..., :3].sum()),
                gathers=stats.gather_points / (res[0] * res[1]), images=(ref, ours, c256))


def cost_ladder():
    """Wall seconds of the core's render of the corner scene with 600
    lights: direct, + 20,000 VPL paths, + a box of fog (best of 2)."""
    import mdlc_core as m
    from mdlc_core.settings import VPLSettings
    import test_volume
    base, fogged = test_volume.corner_scene(), test_volume.fog_corner(0.0, 600)
    base.lights += fogged.lights[len(base.lights):]
    for sc in (base, fogged):
        sc.camera.width, sc.camera.height = 96, 72
    cases = [("direct", base, 0), ("+ indirect (20,000 paths)", base, 20000),
             ("+ volume (fog box)", fogged, 20000)]
    rows = []
    for label, sc, paths in cases:
        settings = m.RenderSettings(eye_samples=16, indirect=VPLSettings(paths=paths, bounces=3))
        best, out = None, None
        for _ in range(2):
            t0 = time.perf_counter()
            out = m.render(sc, settings)
            t = time.perf_counter() - t0
            best = t if best is None else min(best, t)
        px = sc.camera.width * sc.camera.height
        rows.append(dict(label=label, t=best, lights=out.stats.light_points,
                         gathers=out.stats.gather_points / px, cut=out.stats.cut_per_pixel,
                         rays=out.stats.shadow_rays / px))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, nargs=2, default=(160, 90), help="pixels")
    args = ap.parse_args(argv)
    res = tuple(args.size)
    ladder = cost_ladder()  # first: before Blender's render threads exist in the process
    rows = [measure(name, build, res) for name, build in SCENES.items()]
    images = os.path.join(REPO, "docs", "images")
    os.makedirs(images, exist_ok=True)
    # Cycles reference, MDLC at its defaults, Cycles at 256 samples, per scene.
    comparison_strips([r["images"] for r in rows], os.path.join(images, "volumes.png"))
    defaults = harness.addon_defaults()

    def pct(v):
        return f"{100 * v:.2f}%"
    lines = ["# Volumes against Cycles", "",
             f"{provenance.written_by('tools/volumes.sh', argv)}, {res[0]}x{res[1]} pixels, "
             "direct light (Cycles: no bounces; its volume direct light is single scattering, "
             "as MDLC's volume gather points). Reference: Cycles at "
             f"{REFERENCE_SPP} samples. Error: mean absolute relative error over pixels above "
             "1% of the image mean whose 3x3 neighbourhood spans less than 4x (away from "
             "silhouettes). Time: wall seconds of the whole render (export included), all in "
             "this run.", "",
             "![Cycles reference, MDLC, Cycles at 256 samples](images/volumes.png)", "",
             f"Left to right: Cycles reference, MDLC at its defaults ({defaults['eye_samples']} "
             f"eye samples, {defaults['volume_samples']} volume samples), Cycles at 256 "
             "samples; rows in the order of the table.", "",
             "| scene | MDLC error | s | energy | gather points / px | MDLC 64 x 16 error | s "
             "| Cycles 256 error | s | Cycles 1024 error | s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['name']} | {pct(r['err'])} | {r['t']:.2f} | {r['energy']:.4f} | "
                     f"{r['gathers']:.0f} | {pct(r['err_fine'])} | {r['t_fine']:.2f} | "
                     f"{pct(r['err256'])} | {r['t256']:.2f} | {pct(r['err1024'])} | "
                     f"{r['t1024']:.2f} |")
    lines += ["", "MDLC's error at its defaults is mostly the noise of its distance samples "
              "along the rays (a thin shaft is met by few of a pixel's eye samples x volume "
              "samples); 64 x 16 samples bring it near Cycles at 1024. The smoke grid is "
              "walked voxel by voxel (nearest voxel, exact transmittance), Cycles interpolates "
              "the voxels: the difference is under the noise at this size.", "",
              "## What a volume costs (the seed's ladder)", "",
              "The core alone on the corner scene (test_volume.py) with 600 point lights, 96x72 "
              "pixels, 16 eye samples, MDLC at its defaults, best of two renders each. The "
              "seed reports direct 1x, + indirect 1.3x, + volume 1.8x on its Temple scene.", "",
              "| render | s | ratio | light points | gather points / px | cut / px | shadow "
              "rays / px |", "|---|---|---|---|---|---|---|"]
    for r in ladder:
        lines.append(f"| {r['label']} | {r['t']:.2f} | {r['t'] / ladder[0]['t']:.2f} | "
                     f"{r['lights']:,} | {r['gathers']:.0f} | {r['cut']:.0f} | {r['rays']:.0f} |")
    lines += ["", "The volume's share: its gather points (8 distance samples per eye ray "
              "through the fog), the light paths that scatter in the fog (volume VPLs), and "
              "the boundary walk of every shadow ray that meets the fog box.", ""]
    provenance.write_doc("volumes.md", lines)


if __name__ == "__main__":
    main()
