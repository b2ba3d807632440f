"""Render a .blend with the MDLC engine from the command line (bpy module).

Writes OUTPUT.exr (multilayer: Combined, Depth, Normal, Diffuse Color; scene-linear)
and OUTPUT.png (the scene's view transform applied), prints timings and
statistics, and exits non-zero if the engine reported an error.
"""
import argparse
import os
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("blend", nargs="?", default=os.path.join(REPO, "scenes", "showcase.blend"))
    ap.add_argument("--output", help="output path without extension (default out/<scene>)")
    ap.add_argument("--frame", type=int, help="frame to render (default: the scene's current)")
    ap.add_argument("--percentage", type=int, help="resolution percentage override")
    ap.add_argument("--samples", type=int, help="eye samples per pixel override")
    ap.add_argument("--method", choices=("MDLC", "LIGHTCUTS", "EXACT"),
                    help="MDLC's method override (default: the scene's)")
    ap.add_argument("--engine", default="MDLC", help="MDLC (default) or CYCLES for a reference")
    args = ap.parse_args(argv)
    if not os.path.isfile(args.blend):
        print(f"error: no such file: {args.blend}", file=sys.stderr)
        return 2
    name = os.path.splitext(os.path.basename(args.blend))[0]
    output = os.path.abspath(args.output or os.path.join(REPO, "out", name))
    os.makedirs(os.path.dirname(output), exist_ok=True)

    t0 = time.perf_counter()
    import bpy
    sys.path.insert(0, REPO)
    import addon
    from addon.engine import last_render
    addon.register()
    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend))
    scene = bpy.context.scene
    scene.render.engine = args.engine
    if args.frame is not None:
        scene.frame_set(args.frame)
    if args.percentage:
        scene.render.resolution_percentage = args.percentage
    if args.samples:
        scene.mdlc.eye_samples = args.samples
    if args.method:
        scene.mdlc.method = args.method
    settings = scene.render.image_settings
    settings.media_type = "MULTI_LAYER_IMAGE"
    settings.color_depth = "32"
    scene.render.filepath = output + ".exr"
    scene.render.use_file_extension = False
    t1 = time.perf_counter()
    try:
        bpy.ops.render.render(write_still=True)
    except RuntimeError as e:  # the engine's error_set, or Blender's own checks
        print(f"error: {str(e).replace('Error: ', '').strip()}", file=sys.stderr)
        return 1
    t2 = time.perf_counter()
    if args.engine == "MDLC":
        if last_render["error"]:
            print(f"error: {last_render['error']}", file=sys.stderr)
            return 1
        if last_render["stats"] is None:
            print("error: the render produced no result", file=sys.stderr)
            return 1
    png = bpy.context.scene.render.image_settings
    png.media_type = "IMAGE"
    png.file_format = "PNG"
    png.color_depth = "8"
    bpy.data.images["Render Result"].save_render(output + ".png", scene=scene)
    print(f"scene      {args.blend}")
    print(f"wrote      {output}.exr, {output}.png")
    print(f"load       {t1 - t0:.2f} s")
    print(f"render     {t2 - t1:.2f} s")
    stats = last_render.get("stats") if args.engine == "MDLC" else None
    if stats is not None:
        print(f"statistics {stats.summary()}")
        for stage, secs in stats.seconds.items():
            print(f"  {stage:<10} {secs:.3f} s")
        for w in last_render["warnings"]:
            print(f"warning    {w}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
