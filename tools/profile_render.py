"""Where a render's time goes: per-stage wall and core seconds, the share of
the light sum spent inside embreex's shadow-ray queries, pairs and rays per
second, the kernel's bookkeeping per cut pair, peak resident memory.

    python tools/profile_render.py [many-lights|showcase|sun-room|sky-room|SCENE.blend]
                                   [--lights N] [--size W H] [--samples S] [--method M]
                                   [--repeat R] [--window G --pending P]

(Not tools/profile.py: that name would shadow the standard library's profile
module, which cProfile imports, for every script run from tools/.)

many-lights (default): the core-only benchmark of core/tests/scenes.py, N
point lights (10,000) over a floor with boxes at 32x24, 16 eye samples.
showcase or a .blend: rendered through the add-on (bpy) as tools/render.sh
does, at the .blend's own settings unless overridden. With --repeat R the
scene renders R times in this process and the last is reported (the first
includes loading compiled kernels). sun-room, sky-room: the interiors of
tools/interiors.py (160x120, 4 bounces, the add-on's defaults). --window
and --pending set the cut kernel's groups per step and shadow rays per
group per step (cuts/refine.py WINDOW, PENDING; SPLITS = 2 x PENDING). --cold times a first process with an
empty kernel cache (the compile) and a second one.

Bookkeeping per pair = (light-sum core seconds - core seconds inside
shadow-ray queries) / cut pairs: what the cut costs beyond its rays.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(REPO, "core"), os.path.join(REPO, "core", "tests")]


def render_core(args):
    import mdlc_core as m
    from scenes import many_lights_scene
    scene = many_lights_scene(args.lights, *args.size)
    settings = m.RenderSettings(method=args.method or "MDLC", eye_samples=args.samples or 16)
    out = None
    for _ in range(args.repeat):
        out = m.render(scene, settings)
    return out.stats


def render_room(args):
    sys.path.insert(0, os.path.join(REPO, "tools"))
    import interiors
    name = args.scene.split("-")[0]
    for _ in range(args.repeat):
        stats = interiors.render_mdlc(interiors.build(name, (160, 120)))[2]
    return stats


def render_blend(args):
    sys.path.insert(0, os.path.join(REPO, "tools"))
    import render as render_tool
    blend = os.path.join(REPO, "scenes", "showcase.blend") if args.scene == "showcase" \
        else args.scene
    extra = []
    if args.samples:
        extra += ["--samples", str(args.samples)]
    if args.method:
        extra += ["--method", args.method]
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
            if render_tool.main([blend, "--output", os.path.join(tmp, "profile")] + extra):
                raise SystemExit("the render failed")
    from addon.engine import last_render
    return last_render["stats"]


COLD = """
import sys, time
t0 = time.perf_counter()
sys.path[:0] = [{core!r}, {tests!r}]
import mdlc_core as m
from scenes import many_lights_scene
t1 = time.perf_counter()
for glossy in (False, True):
    for method in ("MDLC", "LIGHTCUTS", "EXACT"):
        m.render(many_lights_scene(1000, 8, 6, glossy=glossy),
                 m.RenderSettings(method=method, eye_samples=2))
print(f"{{t1 - t0:.2f}} {{time.perf_counter() - t1:.2f}}")
"""


def cold_start() -> None:
    """A first process with an empty kernel cache, then a second one."""
    import subprocess
    code = COLD.format(core=os.path.join(REPO, "core"), tests=os.path.join(REPO, "core", "tests"))
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, MDLC_CACHE_DIR=cache)
        for name in ("first process (empty cache)", "second process (cached)"):
            out = subprocess.run([sys.executable, "-c", code], env=env, check=True,
                                 capture_output=True, text=True).stdout.split()
            print(f"{name}: import {out[0]} s, six small renders (MDLC, LIGHTCUTS, EXACT; "
                  f"diffuse and glossy) {out[1]} s")


def report(stats) -> None:
    print(stats.summary())
    print("\n| stage | wall s | core s |")
    print("|---|---|---|")
    for stage, secs in stats.seconds.items():
        print(f"| {stage} | {secs:.3f} | |")
    for stage, secs in stats.core_seconds.items():
        print(f"| {stage} (bands) | | {secs:.3f} |")
    ray = stats.ray_seconds
    for kind, secs in ray.items():
        print(f"| inside embreex: {kind} | | {secs:.3f} |")
    light_sum = stats.core_seconds.get("lights_sum", 0.0)
    shadow = ray.get("shadow", 0.0)
    shade = sum(stats.core_seconds.values())
    pairs = max(1, stats.cut_pairs)
    print()
    print(f"cut pairs {stats.cut_pairs:,}, shadow rays {stats.shadow_rays:,}")
    print(f"bookkeeping per pair: {1e6 * (light_sum - shadow) / pairs:.3f} us "
          f"(light sum {light_sum:.3f} core s, of which {shadow:.3f} in shadow-ray queries)")
    print(f"inside embreex: {100 * sum(ray.values()) / max(shade, 1e-9):.1f}% of the bands' "
          f"core seconds ({100 * shadow / max(light_sum, 1e-9):.1f}% of the light sum's)")
    wall = stats.seconds.get("shade", 0.0)
    print(f"pairs per second {stats.cut_pairs / max(wall, 1e-9):,.0f}, shadow rays per second "
          f"{stats.shadow_rays / max(wall, 1e-9):,.0f} (shade wall time)")
    print(f"peak resident memory {stats.peak_memory / 2 ** 20:,.0f} MiB")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene", nargs="?", default="many-lights")
    ap.add_argument("--lights", type=int, default=10000)
    ap.add_argument("--size", type=int, nargs=2, default=(32, 24))
    ap.add_argument("--samples", type=int)
    ap.add_argument("--method", choices=("MDLC", "LIGHTCUTS", "EXACT"))
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--window", type=int, help="groups a cut step refines side by side")
    ap.add_argument("--pending", type=int, help="shadow rays a group may queue per step")
    ap.add_argument("--cold", action="store_true",
                    help="time the compile of the kernels in a fresh process instead")
    args = ap.parse_args(argv)
    if args.cold:
        return cold_start()
    if args.window or args.pending:
        from mdlc_core.cuts import refine
        refine.WINDOW = args.window or refine.WINDOW
        refine.PENDING = args.pending or refine.PENDING
        refine.SPLITS = 2 * refine.PENDING
    render = {"many-lights": render_core, "sun-room": render_room, "sky-room": render_room}
    stats = render.get(args.scene, render_blend)(args)
    report(stats)


if __name__ == "__main__":
    main()
