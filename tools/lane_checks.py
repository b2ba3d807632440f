"""Checks run inside a real Blender by tools/blender_lane.sh (not the bpy
module): `blender -b --python tools/lane_checks.py -- CHECK [ARGS]`.

    panels              the panels ui.SHARED_PANELS lists accept MDLC (exit 1 if not)
    no_camera OUT       save a scene without a camera to OUT.blend
    nothing OUT         save a scene with a camera and a light but no geometry
    motion OUT_DIR      the default cube moving across the frame renders blurred with
                        Motion Blur on and sharp without, the frame restored (exit 1 if not)
    denoise             the default cube at one eye sample with Denoise on: denoised
                        where this Blender carries OpenImageDenoise, else rendered
                        with a warning naming it (exit 1 if not)
"""
import importlib
import sys

import bpy


def extension_module(name: str):
    """The installed extension's submodule (bl_ext.<repository>.mdlc.<name>)."""
    for repo in ("user_default", "blender_org"):
        try:
            return importlib.import_module(f"bl_ext.{repo}.mdlc.{name}")
        except ImportError:
            continue
    raise SystemExit("the MDLC extension is not installed in this Blender")


def panels() -> int:
    ui = extension_module("ui")
    have = sorted(n for n in dir(bpy.types)
                  if "MDLC" in (getattr(getattr(bpy.types, n), "COMPAT_ENGINES", None) or ()))
    missing = ui.missing_panels(have)
    print(f"Blender {bpy.app.version_string}: {len(have)} panels accept MDLC; shared: "
          + ", ".join(sorted(set(have) & ui.SHARED_NAMES)))
    if missing:
        print(f"MISSING: {missing}")
        return 1
    return 0


def save_without(kind: str, path: str) -> int:
    scene = bpy.context.scene
    scene.render.engine = "MDLC"
    for ob in list(scene.objects):
        if (kind == "no_camera" and ob.type == "CAMERA") or (kind == "nothing" and ob.type == "MESH"):
            bpy.data.objects.remove(ob)
    if kind == "no_camera":
        scene.camera = None
    bpy.ops.wm.save_as_mainfile(filepath=path)
    return 0


def motion(out_dir: str) -> int:
    """Render the startup scene's cube moving 4 m over frames 1-2 at frame
    1.5 with and without motion blur (engine.frame_set in a real Blender)."""
    import numpy as np
    engine = extension_module("engine")
    scene = bpy.context.scene
    scene.render.engine = "MDLC"
    scene.render.resolution_x, scene.render.resolution_y = 64, 36
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.mdlc.eye_samples, scene.mdlc.indirect_paths = 16, 0
    cube = bpy.data.objects["Cube"]
    for frame, x in ((1, -2.0), (2, 2.0)):
        cube.location.x = x
        cube.keyframe_insert("location", index=0, frame=frame)
    scene.frame_set(1, subframe=0.5)
    images = []
    for blur in (False, True):
        scene.render.use_motion_blur = blur
        scene.render.filepath = f"{out_dir}/motion_{int(blur)}.exr"
        bpy.ops.render.render(write_still=True)
        if engine.last_render["error"]:
            print(f"motion blur: FAILED: {engine.last_render['error']}")
            return 1
        image = bpy.data.images.load(scene.render.filepath)
        images.append(np.array(image.pixels[:]).reshape(36, 64, 4)[..., :3])
    diff = float(np.abs(images[1] - images[0]).mean())
    restored = scene.frame_current == 1 and abs(scene.frame_subframe - 0.5) < 1e-6
    warned = [w for w in engine.last_render["warnings"] if "otion blur" in w]
    print(f"motion blur: mean |blurred - sharp| {diff:.4f}, frame restored {restored}, "
          f"warnings {warned}")
    return 0 if diff > 0.005 and restored and not warned else 1


def denoise() -> int:
    """Render the startup scene at one eye sample with Denoise on. Where
    this Blender carries OpenImageDenoise (loaded in the process), the image
    must be denoised without a warning; where the build has none (Debian's
    packaged Blender), the render must still succeed, with a warning that
    names the library."""
    import os
    engine = extension_module("engine")
    scene = bpy.context.scene
    scene.render.engine = "MDLC"
    scene.render.resolution_x, scene.render.resolution_y = 64, 36
    scene.render.resolution_percentage = 100
    scene.mdlc.eye_samples, scene.mdlc.indirect_paths = 1, 0
    scene.mdlc.use_denoising = True
    maps = "/proc/self/maps"
    shipped = os.path.exists(maps) and "OpenImageDenoise" in open(maps).read()
    bpy.ops.render.render()
    last = engine.last_render
    warned = [w for w in last["warnings"] if "OpenImageDenoise" in w]
    print(f"denoise: library in this Blender {shipped}, denoised {last.get('denoised')}, "
          f"error {last['error']}, warned {bool(warned)}")
    if last["error"]:
        return 1
    return 0 if (last.get("denoised") and not warned if shipped
                 else not last.get("denoised") and warned) else 1


def volume() -> int:
    """Render the startup scene inside a box of Principled Volume fog (a
    material with a volume and no surface) in a real Blender: the fog must
    brighten the background (light scattered towards the camera), finite,
    without an error; Volume Direct holds that light."""
    import numpy as np
    engine = extension_module("engine")
    scene = bpy.context.scene
    scene.render.engine = "MDLC"
    scene.render.resolution_x, scene.render.resolution_y = 48, 27
    scene.render.resolution_percentage = 100
    scene.mdlc.eye_samples, scene.mdlc.indirect_paths = 4, 0
    bpy.ops.mesh.primitive_cube_add(size=12.0)
    fog = bpy.data.materials.new("Fog")
    fog.use_nodes = True
    nodes = fog.node_tree.nodes
    out = next(n for n in nodes if n.type == "OUTPUT_MATERIAL")
    for link in list(out.inputs["Surface"].links):
        fog.node_tree.links.remove(link)
    vol = nodes.new("ShaderNodeVolumePrincipled")
    vol.inputs["Density"].default_value = 0.1
    fog.node_tree.links.new(vol.outputs[0], out.inputs["Volume"])
    bpy.context.object.data.materials.append(fog)
    bpy.ops.render.render()
    last = engine.last_render
    stats = last["stats"]
    ok = not last["error"] and stats is not None and not stats.nonfinite
    corner = None
    if ok:
        result = bpy.data.images["Render Result"]
        path = bpy.app.tempdir + "volume.exr"
        scene.render.image_settings.file_format = "OPEN_EXR"
        result.save_render(filepath=path)
        image = bpy.data.images.load(path)
        pixels = np.array(image.pixels[:]).reshape(27, 48, 4)
        corner = float(pixels[-3:, :3, :3].mean())  # top left: fog in front of the sky
    print(f"volume: error {last['error']}, gather points per pixel "
          f"{stats.gather_points / max(1, stats.pixels) if stats else 0:.1f}, sky corner {corner}")
    return 0 if ok and corner is not None and corner > 0 else 1


if __name__ == "__main__":
    args = sys.argv[sys.argv.index("--") + 1:]
    if args[0] == "panels":
        code = panels()
    elif args[0] == "motion":
        code = motion(args[1])
    elif args[0] == "denoise":
        code = denoise()
    elif args[0] == "volume":
        code = volume()
    else:
        code = save_without(args[0], args[1])
    sys.exit(code)
