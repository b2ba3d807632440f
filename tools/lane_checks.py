"""Checks run inside a real Blender by tools/blender_lane.sh (not the bpy
module): `blender -b --python tools/lane_checks.py -- CHECK [ARGS]`.

    panels              the panels ui.SHARED_PANELS lists accept MDLC (exit 1 if not)
    no_camera OUT       save a scene without a camera to OUT.blend
    nothing OUT         save a scene with a camera and a light but no geometry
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


if __name__ == "__main__":
    args = sys.argv[sys.argv.index("--") + 1:]
    code = panels() if args[0] == "panels" else save_without(args[0], args[1])
    sys.exit(code)
