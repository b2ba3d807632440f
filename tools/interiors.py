"""Interiors lit through a window (scenes/rooms.py: the sun room, and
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
RGB over the reference's). The acceptance pair (MDLC's defaults, Cycles at
1024 spp) renders HEADLINE_REPEATS times each and reports the median time
(the images are the same: fixed seeds): identical MDLC renders took
10.3-14.2 s in one run of the sun room at c0abd64.

Writes docs/interiors.md and docs/images/interiors_*.png.

    tools/interiors.sh [--size W H] [--ref-spp N] [--scenes sun sky] [--quick]
"""
import argparse
import inspect
import os
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [REPO, os.path.join(REPO, "blender_tests"), os.path.join(REPO, "core"),
                os.path.join(REPO, "scenes"), os.path.join(REPO, "tools")]

import numpy as np  # noqa: E402

import bpy  # noqa: E402
import harness  # noqa: E402
import rooms  # noqa: E402
import provenance  # noqa: E402
import reference_cache  # noqa: E402
from addon.engine import last_render  # noqa: E402

BOUNCES = 4
SCENES = {"sun": ("sun room (sun through a window, diffuse)", rooms.sun_room),
          "sky": ("sky room (forest.exr through a window, glossy floor)", rooms.sky_room)}


def build(name, res):
    return SCENES[name][1](harness.factory_scene(res))


def reference(name, res, spp):
    """Cycles at spp samples, seed 7 (RGB, cached)."""
    builders = (rooms._material, rooms._box, rooms._room, rooms._black_world, SCENES[name][1])
    parts = ("interiors", name, tuple(res), spp, BOUNCES, bpy.app.version_string,
             [inspect.getsource(f) for f in builders], inspect.getsource(harness.render_cycles))

    def compute():
        scene = build(name, res)
        return harness.render_cycles(scene, spp, seed=7, bounces=BOUNCES)["Combined"][..., :3]
    return reference_cache.cached(f"interior_{name}_", parts, compute)


def metrics(img, ref):
    rgb = img[..., :3]
    return dict(rmse=harness.relative_rmse(rgb, ref), error=harness.relative_error(rgb, ref),
                blotches=harness.blotch_share(rgb, ref), energy=harness.energy_ratio(rgb, ref))


HEADLINE_REPEATS, HEADLINE_SPP = 3, 1024  # the acceptance pair's renders; Cycles' samples


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def repeated(fn, repeats):
    """fn() `repeats` times: (the first result, the median time, all times);
    fn returns (image, seconds, ...)."""
    runs = [fn() for _ in range(repeats)]
    times = [r[1] for r in runs]
    return runs[0], float(np.median(times)), times


def render_mdlc(scene, **changed):
    """MDLC with the add-on's defaults and `changed`: (image, seconds, stats)."""
    settings = dict(harness.addon_defaults(), indirect_bounces=BOUNCES, method="MDLC",
                    **changed)
    img, t = timed(lambda: harness.render_mdlc(scene, **settings)["Combined"])
    return img, t, last_render["stats"]


def mdlc_series(quick, name):
    """(series, label, changed settings) of the MDLC renders, each series
    varying one setting of the add-on's defaults: the clamp with and
    without compensation, light paths, Where the Camera Looks off, edge
    samples, and for the sky room the world's directions."""
    clamps = (0.01, 0.1) if quick else (0.01, 0.05, 0.1, 0.2)
    out = [("clamp, no compensation", f"clamp {c:g}",
            dict(indirect_clamp=c, indirect_compensation=False)) for c in clamps]
    out += [("clamp + compensation", f"clamp {c:g}",
             dict(indirect_clamp=c, indirect_compensation=True)) for c in clamps]
    paths = (10000, 30000) if quick else (30000, 100000, 300000, 1000000)
    out += [("light paths", f"{p:,} paths", dict(indirect_paths=p)) for p in paths]
    out += [("where the camera looks", "off", dict(camera_importance=False))]
    edges = (0, 64) if quick else (0, 64, 128, 256)
    out += [("edge samples", f"edge {e}", dict(edge_samples=e)) for e in edges]
    if name == "sky":
        worlds = (4096,) if quick else (1024, 4096, 16384)
        out += [("world directions", f"world {n}", dict(world_samples=n)) for n in worlds]
    return out


BEFORE = dict(indirect_clamp=0.01, indirect_compensation=False, edge_samples=0,
              camera_importance=False)
BEFORE_LABEL = "MDLC before (clamp 0.01, no compensation, edge pass or camera importance)"


def measure(name, res, ref_spp, quick):
    ref = reference(name, res, ref_spp)
    scene = build(name, res)
    rows, images = [], {}
    for spp in ((16, 64) if quick else (64, 256, HEADLINE_SPP)):
        (img, _), t, times = repeated(
            lambda: timed(lambda: harness.render_cycles(scene, spp, seed=0,
                                                        bounces=BOUNCES)["Combined"]),
            HEADLINE_REPEATS if spp == HEADLINE_SPP else 1)
        rows.append(dict(series="Cycles", label=f"{spp} spp", t=t, times=times,
                         **metrics(img, ref)))
        images["cycles"] = (f"Cycles {spp} spp ({t:.0f} s)", img)
    render_mdlc(scene, indirect_paths=1000)  # compile and warm up
    px = res[0] * res[1]
    runs = [("MDLC defaults", "defaults", {}), ("MDLC before", "before", BEFORE)]
    for series, label, changed in runs + mdlc_series(quick, name):
        (img, _, stats), t, times = repeated(
            lambda: render_mdlc(scene, **changed),
            HEADLINE_REPEATS if label == "defaults" and not quick else 1)
        rows.append(dict(series=series, label=label, t=t, times=times, vpls=stats.vpls,
                         paths=stats.light_paths,
                         gathers=stats.gather_points / px, cut=stats.cut_pairs / px,
                         memory=stats.peak_memory / 2 ** 20, **metrics(img, ref)))
        if label in ("defaults", "before"):
            title = (BEFORE_LABEL if label == "before" else "MDLC defaults") + f" ({t:.0f} s)"
            images[label] = (title, img)
    return dict(name=name, title=SCENES[name][0], rows=rows, ref=ref, images=images)


def tone(img, scale):
    """Display encoding of linear RGB: exposure `scale`, clipped, gamma 2.2."""
    return np.clip(img[..., :3] * scale, 0.0, 1.0) ** (1.0 / 2.2)


def pictures(result, path):
    """Reference, Cycles, MDLC before and after, and after's difference to
    the reference (blurred over 5x5 pixels, +-25%)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ref = result["ref"]
    scale = 0.5 / max(float(np.percentile(ref.mean(axis=-1), 90)), 1e-9)
    panels = [("Cycles reference", ref)] + [result["images"][k] for k in
                                            ("cycles", "before", "defaults")]
    fig, axes = plt.subplots(1, 5, figsize=(17, 3.0), dpi=100)
    for ax, (title, img) in zip(axes, panels):
        ax.imshow(tone(img, scale)[::-1])  # row 0 is the bottom
        ax.set_title(title, fontsize=8)
        ax.axis("off")
    after = result["images"]["defaults"][1][..., :3].mean(axis=-1)
    r = ref.mean(axis=-1)
    blur = [np.lib.stride_tricks.sliding_window_view(np.pad(a, 2, mode="edge"), (5, 5))
            .mean(axis=(-1, -2)) for a in (after, r)]
    diff = (blur[0] - blur[1]) / np.maximum(blur[1], 1e-9)
    im = axes[4].imshow(diff[::-1], cmap="RdBu_r", vmin=-0.25, vmax=0.25)
    axes[4].set_title("MDLC defaults - reference, relative (5x5 mean)", fontsize=8)
    axes[4].axis("off")
    fig.colorbar(im, ax=axes[4], fraction=0.04)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def chart(result, path):
    """Relative RMSE against time, log-log, per series."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    series = list(dict.fromkeys(r["series"] for r in result["rows"]))
    for name, marker in zip(series, ("o-", "*", "x", "s--", "^-", "d-", "v-")):
        pts = [r for r in result["rows"] if r["series"] == name]
        ax.plot([r["t"] for r in pts], [100 * r["rmse"] for r in pts], marker, label=name)
        for r in pts:
            ax.annotate(r["label"], (r["t"], 100 * r["rmse"]), fontsize=7,
                        textcoords="offset points", xytext=(4, 3))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("render time, s (wall, this machine, this run)")
    ax.set_ylabel("relative RMSE against the reference, %")
    ax.set_title(result["title"], fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def summary(result):
    """The acceptance figures: MDLC's defaults against Cycles at 1024 spp."""
    rows = {(r["series"], r["label"]): r for r in result["rows"]}
    ours, cycles = rows[("MDLC defaults", "defaults")], rows.get(("Cycles", f"{HEADLINE_SPP} spp"))
    if cycles is None:
        return []
    def runs(r):
        return ", ".join(f"{t:.1f}" for t in r["times"])
    return [f"MDLC's defaults: relative RMSE {100 * ours['rmse']:.2f}% in {ours['t']:.1f} s, "
            f"Cycles at {HEADLINE_SPP} spp {100 * cycles['rmse']:.2f}% in {cycles['t']:.1f} s "
            f"({ours['t'] / cycles['t']:.2f}x its time; median times of {len(ours['times'])} "
            f"and {len(cycles['times'])} renders: {runs(ours)} s and {runs(cycles)} s); blotches "
            f"{100 * ours['blotches']:.3f}% of pixels, energy {ours['energy']:.4f}.", ""]


def table(result):
    lines = ["| engine / series | setting | time s | rel. RMSE | mean rel. error | blotches "
             "| energy | paths traced | VPLs | gather pts / px | cut / px | process peak MiB |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        extra = (f"{r['paths']:,} | {r['vpls']:,} | {r['gathers']:.1f} | {r['cut']:,.0f} "
                 f"| {r['memory']:,.0f}" if "vpls" in r else "| | | |")
        lines.append(f"| {r['series']} | {r['label']} | {r['t']:.2f} | {100 * r['rmse']:.2f}% "
                     f"| {100 * r['error']:.2f}% | {100 * r['blotches']:.3f}% "
                     f"| {r['energy']:.4f} | {extra} |")
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, nargs=2, default=(160, 120))
    ap.add_argument("--ref-spp", type=int, default=16384)
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    ap.add_argument("--quick", action="store_true", help="fewer renders, for a smoke test")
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
    images = os.path.join(REPO, "docs", "images")
    os.makedirs(images, exist_ok=True)
    lines = ["# Interiors: indirect light without blotches", "",
             f"{provenance.written_by('tools/interiors.sh', argv)}, {res[0]}x{res[1]} pixels, "
             f"{BOUNCES} diffuse bounces, no caustics. Reference: Cycles {args.ref_spp} spp "
             "(seed 7, cached). Relative RMSE: RMS of the difference over the reference's "
             "mean; blotches: share of pixels brighter than 2x the reference (the pixel and "
             "its 3x3 mean); energy: total RGB over the reference's; time: wall seconds of "
             "the render, export included, all renders in this run (MDLC's defaults and "
             f"Cycles at {HEADLINE_SPP} spp: the median of {HEADLINE_REPEATS} renders, all "
             "of them given below). VPLs, gather points "
             "and cut pairs per pixel and light paths traced from the render's "
             "statistics; process peak MiB: the process's peak resident memory so far (it never falls, so the rows after the 1,000,000-path render repeat its peak).", "",
             "What removes the blotches and keeps the light (README, Settings):", "",
             "- **Clamp with compensation** (Kollig and Keller 2004; "
             "core/mdlc_core/gather/compensation.py). A VPL lights a point at distance d "
             "with 1 / max(d^2, c^2), c = clamp x the scene's half-diagonal: no blotches, "
             "but the light surfaces closer than c exchange is lost. Each surface gather "
             "point traces one cosine ray of length c. A hit y becomes one more gather "
             "point of the pixel, weighted by (1 - d^2 / c^2) and seeing light of one "
             "bounce fewer, so the estimator stays unbiased for diffuse surfaces "
             "(core/tests/test_indirect.py: the integrating sphere with clamp 0.6 loses "
             "13% of its indirect light without, none within 0.6% with). Glossy lobes "
             "keep the clamp's bias.",
             "- **Edge pass** (core/mdlc_core/renderer/schedule.py). Pixels whose 3x3 "
             "neighbourhood spans more than 3x after the first pass (the sun patch, the "
             "window frame) are rendered again with Edge Samples eye rays.",
             "- **Stratified light paths** (core/mdlc_core/lights/vpl.py). Paths leave the "
             "lights from a scrambled (0, 2)-net, so the number of sun paths that pass "
             "the window does not vary from render to render.",
             "- **Where the camera looks** (core/mdlc_core/lights/importance.py; Georgiev "
             "and Slusallek 2010). First hits of 1,024 pilot eye rays estimate, with 16 "
             "shadow rays each, what every VPL adds to the image; a VPL is kept with "
             "probability up to 1 (at least 1 in 20) and its light divided by it, and a "
             "pilot batch plans as many more paths as make up for those dropped (paths "
             "traced). The world's directions follow the light those points receive "
             "through the window, and light paths leave the world along directions of "
             "their own.", ""]
    for name in args.scenes:
        result = measure(name, res, args.ref_spp, args.quick)
        for r in result["rows"]:
            print(r, flush=True)
        pictures(result, os.path.join(images, f"interiors_{name}.png"))
        chart(result, os.path.join(images, f"interiors_{name}_chart.png"))
        lines += [f"## {result['title']}", "", f"![pictures](images/interiors_{name}.png)", "",
                  f"![relative RMSE against time](images/interiors_{name}_chart.png)", ""]
        lines += summary(result) + table(result) + [""]
    provenance.write_doc("interiors.md", lines)


if __name__ == "__main__":
    main()
