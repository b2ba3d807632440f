"""MDLC against Cycles on the bundled and shared scenes.

Prints a table and writes docs/validation.md and side-by-side pictures
docs/images/validate_<scene>.png (left MDLC, right Cycles, AgX-like display
by x / (1 + x) and sRGB gamma). Cycles: CPU, fixed seeds, no denoising;
direct light only, except the Cornell boxes and the environment-lit scene
with indirect light (4 diffuse bounces in both engines, Cycles without
caustics). The seed-to-seed difference is Cycles' own noise floor.

    .venv/bin/python tools/validate_cycles.py [--resolution 96 54] [--cycles-spp 4096]
        [--method MDLC|LIGHTCUTS|EXACT]
"""
import argparse
import os
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(REPO, "blender_tests"), os.path.join(REPO, "scenes"),
                os.path.join(REPO, "core")]

import numpy as np  # noqa: E402

import bpy  # noqa: E402
import harness  # noqa: E402
import showcase  # noqa: E402
import suzannes  # noqa: E402
import provenance  # noqa: E402


def picture(path, ours, ref):
    def display(x):
        x = np.clip(x[..., :3], 0, None)
        return (x / (1 + x)) ** (1 / 2.2)
    img = np.concatenate([display(ours), display(ref)], axis=1)
    img = np.repeat(np.repeat(img, 4, 0), 4, 1)
    h, w = img.shape[:2]
    im = bpy.data.images.new("validate", w, h)
    im.pixels.foreach_set(np.concatenate([img, np.ones((h, w, 1))], -1).astype(np.float32).ravel())
    im.filepath_raw = path
    im.file_format = "PNG"
    im.save()
    bpy.data.images.remove(im)


def scenes(res):
    yield "default cube", lambda: (harness.factory_scene(res), harness.diffuse_materials())[0]
    yield "showcase (each light type)", lambda: (harness.factory_scene(), showcase.build(res))[1]

    def emissive():
        scene = harness.factory_scene(res)
        harness.add_emissive_lamp(scene)
        harness.diffuse_materials()
        return scene
    yield "emissive plane", emissive

    def environment():
        scene = harness.factory_scene(res)
        harness.use_environment_map(scene, "forest.exr", strength=1.5)
        harness.diffuse_materials()
        return scene
    yield "environment map (forest.exr)", environment
    yield "environment map, indirect", environment, 4
    yield "Suzannes (smooth, grazing light)", lambda: suzannes.build(
        harness.factory_scene(), resolution=res)
    yield "Cornell box (USD), indirect", lambda: harness.open_cornell_usd((64, 64)), 4
    yield "Cornell box (OBJ), indirect", lambda: harness.open_cornell_obj((64, 64)), 4
    for name in ("gltfio_04_lights", "appleseed_duplis_06_dupli_lights",
                 "appleseed_duplis_07_dupli_area_lights"):
        def load(name=name):
            s = harness.open_blend(os.path.join(harness.SHARED_SCENES, "blend", name + ".blend"), res)
            harness.set_black_world(s)
            harness.replace_with_principled()
            harness.diffuse_materials()
            return s
        yield name, load


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--resolution", type=int, nargs=2, default=(96, 54))
    ap.add_argument("--cycles-spp", type=int, default=4096)
    ap.add_argument("--mdlc-spp", type=int, default=128)
    ap.add_argument("--area-points", type=int, default=64)
    ap.add_argument("--convergence", type=int, nargs="*", default=[16, 64, 256, 1024])
    ap.add_argument("--method", default="MDLC", choices=("MDLC", "LIGHTCUTS", "EXACT"))
    ap.add_argument("--indirect-paths", type=int, default=40000)
    args = ap.parse_args()
    rows = []
    for label, build, *bounces in scenes(tuple(args.resolution)):
        bounces = bounces[0] if bounces else 0
        scene = build()
        t0 = time.perf_counter()
        ours = harness.render_mdlc(scene, eye_samples=args.mdlc_spp, method=args.method,
                                   area_light_samples=args.area_points,
                                   sphere_light_samples=64, sun_samples=64,
                                   emission_samples=1024, world_samples=1024,
                                   indirect_paths=args.indirect_paths if bounces else 0,
                                   indirect_bounces=max(1, bounces))["Combined"]
        t1 = time.perf_counter()
        ref = harness.render_cycles(scene, args.cycles_spp, seed=0, bounces=bounces)["Combined"]
        t2 = time.perf_counter()
        ref2 = harness.render_cycles(scene, args.cycles_spp, seed=1, bounces=bounces)["Combined"]
        err = harness.relative_error(ours, ref)
        inner = harness.relative_error(ours, ref, edge_contrast=3.0)
        floor = harness.relative_error(ref2, ref)
        ratio = float(ours[..., :3].sum() / ref[..., :3].sum())
        slug = "_".join("".join(c if c.isalnum() or c == "_" else " " for c in label).split()[:3])
        picture(os.path.join(REPO, "docs", "images", f"validate_{slug}.png"), ours, ref)
        rows.append((label, bounces, err, inner, floor, ratio, t1 - t0, t2 - t1, slug))
        print(f"{label:40s} error {100 * err:5.2f}% (away from edges {100 * inner:5.2f}%)  "
              f"Cycles floor {100 * floor:5.2f}%  energy {ratio:.4f}  MDLC {t1 - t0:6.1f} s  "
              f"Cycles {t2 - t1:6.1f} s", flush=True)
    # Error against pixel samples on the default cube, whose silhouettes
    # against the black world dominate its error.
    scene = harness.factory_scene(tuple(args.resolution))
    harness.diffuse_materials()
    ref = harness.render_cycles(scene, args.cycles_spp, seed=0)["Combined"]
    convergence = []
    for spp in args.convergence:
        t0 = time.perf_counter()
        ours = harness.render_mdlc(scene, eye_samples=spp, method=args.method)["Combined"]
        convergence.append((spp, harness.relative_error(ours, ref), time.perf_counter() - t0))
        print(f"default cube, {spp:5d} samples/pixel: error {100 * convergence[-1][1]:5.2f}%  "
              f"{convergence[-1][2]:6.1f} s", flush=True)
    w, h = args.resolution
    lines = ["# Validation against Cycles", "",
             f"Written by `tools/validate_cycles.py` at commit {provenance.commit()} ({w}x{h} px, Cornell boxes 64x64; MDLC "
             f"method {args.method}, {args.mdlc_spp} samples/pixel, {args.indirect_paths} "
             f"indirect paths where indirect; Cycles {args.cycles_spp} samples/pixel, CPU, "
             "same Blackman-Harris 1.5 px filter, black world unless lit by one).",
             "Error: mean absolute relative error over pixels brighter than 1% of the image "
             "mean; away from edges: over those whose 3x3 neighbourhood spans less than 3x "
             "(silhouettes against black and the outlines of lamps seen directly need >= 1024 "
             "samples per pixel in either engine); floor: Cycles seed 0 against seed 1; "
             "energy: sum of MDLC / sum of Cycles. Bounces: diffuse bounces of both engines "
             "(0: direct light only; Cycles without caustics, which MDLC does not carry).", "",
             "| scene | bounces | error | away from edges | Cycles floor | energy | MDLC s | "
             "Cycles s |", "|---|---|---|---|---|---|---|---|"]
    for label, bounces, err, inner, floor, ratio, tm, tc, _ in rows:
        lines.append(f"| {label} | {bounces} | {100 * err:.2f}% | {100 * inner:.2f}% | "
                     f"{100 * floor:.2f}% | {ratio:.4f} | {tm:.1f} | {tc:.1f} |")
    lines += ["", "Default cube: MDLC error against its pixel samples (same Cycles reference):",
              "", "| samples/pixel | error | MDLC s |", "|---|---|---|"]
    lines += [f"| {spp} | {100 * err:.2f}% | {t:.1f} |" for spp, err, t in convergence]
    lines += ["", "Left MDLC, right Cycles:", ""]
    lines += [f"![{label}](images/validate_{slug}.png)" for label, *_, slug in rows]
    with open(os.path.join(REPO, "docs", "validation.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
