"""Speed against accuracy: MDLC (error ratio and VPL sweeps) and Cycles
(sample sweep) against a converged Cycles reference, on four scenes:

  many lights   a floor, boxes and monkeys under 2,000 coloured point lights
  environment   the default cube, a monkey and a floor lit by forest.exr
  interior      a closed room lit by the sun through one window (indirect
                light dominates), 4 bounces
  Cornell box   McGuire's CornellBox-Original.obj (../shared/scenes), 4 bounces

MDLC's series vary one setting of the add-on's defaults each (the
others stay at the defaults). Both engines render diffuse Principled materials with the scene's diffuse
bounces (2 for the first two) and no caustics (what MDLC's VPLs carry);
Cycles on the CPU, no denoising or adaptive sampling. Error: mean absolute relative error over pixels above
1% of the mean (blender_tests/harness.relative_error). Time: wall seconds
of bpy.ops.render.render, export included, all in this run on this machine.

Writes docs/speed_accuracy.md (tables) and docs/images/speed_accuracy_*.png
(error against time, log-log).

    tools/speed_accuracy.sh [--quick] [--size W H] [--scenes N ...]
"""
import argparse
import os
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(REPO, "blender_tests"), os.path.join(REPO, "core"),
                os.path.join(REPO, "scenes")]

import numpy as np  # noqa: E402

import bpy  # noqa: E402
import harness  # noqa: E402
import provenance  # noqa: E402
import rooms  # noqa: E402



def many_lights(res, count=2000, seed=3):
    scene = harness.factory_scene(res)
    bpy.data.objects.remove(bpy.data.objects["Light"])
    harness.add_floor(0.6)
    bpy.ops.mesh.primitive_monkey_add(location=(2.5, 0.5, 0.0))
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=(-2.5, 1.0, -0.5))
    rng = np.random.default_rng(seed)
    for i in range(count):
        data = bpy.data.lights.new(f"L{i}", "POINT")
        data.energy = 3000.0 / count
        data.color = rng.uniform(0.2, 1.0, 3)
        data.shadow_soft_size = 0.0
        ob = bpy.data.objects.new(f"L{i}", data)
        ob.location = (*rng.uniform(-8, 8, 2), rng.uniform(0.5, 4.0))
        scene.collection.objects.link(ob)
    harness.replace_with_principled()
    harness.diffuse_materials()
    return scene


def environment(res):
    scene = harness.factory_scene(res)
    harness.use_environment_map(scene, "forest.exr", strength=1.5)
    harness.add_floor(0.6)
    bpy.ops.mesh.primitive_monkey_add(location=(2.5, 0.5, 0.0))
    harness.replace_with_principled()
    harness.diffuse_materials()
    return scene


def interior(res):
    """scenes/rooms.py's sun room: a closed 6 x 4 x 3 m room, the sun
    shining in through one window onto the floor."""
    return rooms.sun_room(harness.factory_scene(res))


def cornell(res):
    return harness.open_cornell_obj(res)


# (name, builder, diffuse bounces)
SCENES = [("many lights (2,000 point lights)", many_lights, 2),
          ("environment (forest.exr)", environment, 2),
          ("interior (sun through a window)", interior, 4),
          ("Cornell box (OBJ)", cornell, 4)]


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def sweep(name, build, res, quick, bounces):
    scene = build(res)
    ref_spp = 256 if quick else 4096
    ref, t_ref = timed(lambda: harness.render_cycles(scene, ref_spp, seed=7, bounces=bounces))
    ref = ref["Combined"]
    rows = []

    def row(series, label, img, t):
        rows.append((series, label, t, harness.relative_error(img["Combined"], ref),
                     harness.relative_error(img["Combined"], ref, edge_contrast=3.0)))

    for spp in ((4, 16, 64) if quick else (4, 16, 64, 256, 1024)):
        img, t = timed(lambda: harness.render_cycles(scene, spp, seed=0, bounces=bounces))
        row("Cycles", f"{spp} spp", img, t)
    defaults = harness.addon_defaults()
    paths, eye, ratio = (defaults[k] for k in ("indirect_paths", "eye_samples", "error_ratio"))

    def mdlc(**changed):
        settings = dict(defaults, indirect_bounces=bounces, method="MDLC", **changed)
        return timed(lambda: harness.render_mdlc(scene, **settings))

    for r in ((0.1, 0.02) if quick else (0.1, 0.05, 0.02, 0.01)):
        row("MDLC error ratio", f"{r:g} ({eye} spp, {paths} paths)", *mdlc(error_ratio=r))
    for p in ((1000, 4000) if quick else (10000, 40000, 100000, 200000)):
        row("MDLC VPL paths", f"{p} ({eye} spp, ratio {ratio:g})", *mdlc(indirect_paths=p))
    for e in ((4, 16) if quick else (4, 16, 64)):
        row("MDLC eye samples", f"{e} spp (ratio {ratio:g}, {paths} paths)", *mdlc(eye_samples=e))
    return dict(name=name, rows=rows, ref=(ref_spp, t_ref), bounces=bounces)


def plot(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), dpi=110, sharey=True)
    for ax, column, title in ((axes[0], 3, "every pixel"), (axes[1], 4, "away from edges")):
        for series, marker in (("Cycles", "o-"), ("MDLC error ratio", "s-"),
                               ("MDLC VPL paths", "^-"), ("MDLC eye samples", "d-")):
            pts = [(r[2], r[column], r[1]) for r in result["rows"] if r[0] == series]
            if not pts:
                continue
            ax.plot([p[0] for p in pts], [100 * p[1] for p in pts], marker, label=series)
            for t, e, label in pts:
                ax.annotate(label.split(" (")[0], (t, 100 * e), fontsize=7,
                            textcoords="offset points", xytext=(4, 3))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("render time, s (wall, this machine)")
        ax.set_title(f"{result['name']}: {title}")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("mean relative error vs converged Cycles, %")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="lower resolution and fewer points")
    ap.add_argument("--size", type=int, nargs=2, help="pixels (default 320 180, quick 48 27)")
    ap.add_argument("--scenes", type=int, nargs="+", default=list(range(len(SCENES))),
                    help="which scenes, by index (default all)")
    args = ap.parse_args(argv)
    res = tuple(args.size or ((48, 27) if args.quick else (320, 180)))
    results = [sweep(*SCENES[i][:2], res, args.quick, SCENES[i][2]) for i in args.scenes]
    images = os.path.join(REPO, "docs", "images")
    os.makedirs(images, exist_ok=True)
    lines = ["# Speed against accuracy", "",
             f"{provenance.written_by('tools/speed_accuracy.sh', argv)}, "
             f"{res[0]}x{res[1]} pixels. Both engines: diffuse materials, the scene's "
             "diffuse bounces, no caustics. Error: mean absolute relative error against Cycles at the "
             "reference sample count (another seed), over every pixel and away from edges "
             "(pixels whose 3x3 neighbourhood spans less than 3x: silhouettes and lamp "
             "outlines need many pixel samples in either engine); time: wall seconds of the "
             "whole render, export included.", ""]
    for i, r in zip(args.scenes, results):
        png = f"speed_accuracy_{i}.png"
        plot(r, os.path.join(images, png))
        lines += [f"## {r['name']}", "",
                  f"Reference: Cycles {r['ref'][0]} spp, {r['ref'][1]:.1f} s; "
                  f"{r['bounces']} diffuse bounces.", "",
                  f"![error against time](images/{png})", "",
                  "| engine | setting | time s | error | away from edges |", "|---|---|---|---|---|"]
        lines += [f"| {s} | {label} | {t:.2f} | {100 * e:.2f}% | {100 * inner:.2f}% |"
                  for s, label, t, e, inner in r["rows"]]
        lines.append("")
    provenance.write_doc("speed_accuracy.md", lines)


if __name__ == "__main__":
    main()
