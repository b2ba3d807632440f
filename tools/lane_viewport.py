"""The rendered viewport and material previews in a real Blender window
(tools/blender_lane.sh, under Xvfb with xwd and netpbm in the root):

    blender FILE.blend --python tools/lane_viewport.py -- OUT_DIR

Switches the largest 3D view to Rendered shading in camera view and times,
from the moment of each change, the first image and the refined image,
the restart after the view moves and after a material edit; then renders
the same size with F12 at preview settings. Saves OUT_DIR/viewport_first.png
and viewport_refined.png (the 3D view), and the preview icons of a diffuse,
a metal and a glass material, rendered by MDLC, as OUT_DIR/preview_NAME.png
with the time each took. Prints one line per measurement, then quits.
"""
import os
import sys
import time

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lane_xwd import largest_area, shoot  # noqa: E402

OUT = sys.argv[sys.argv.index("--") + 1]
POLL = 0.05  # seconds between checks


def addon_module(name):
    """The installed add-on's module `name` (engine, viewport, properties)."""
    for key, module in sys.modules.items():
        if key.endswith(f".{name}") and ("mdlc" in key or key.startswith("bl_ext")):
            if hasattr(module, {"viewport": "LIVE", "engine": "last_render",
                                "properties": "PREVIEW"}[name]):
                return module
    raise RuntimeError(f"MDLC's {name} module is not loaded")


def session():
    live = list(addon_module("viewport").LIVE)
    return live[0] if live else None


def view():
    window, area = largest_area("VIEW_3D")
    return area, area.spaces.active


state = {"step": "start"}
results = []


def report(line):
    print(line, flush=True)
    results.append(line)


def frame_of(generation):
    s = session()
    f = s.frame if s is not None else None
    return f if f is not None and f.generation >= generation else None


def step():
    st = state
    now = time.perf_counter()
    if st["step"] == "start":
        bpy.context.scene.render.engine = "MDLC"
        area, space = view()
        space.region_3d.view_perspective = "CAMERA"
        space.overlay.show_overlays = False
        space.shading.type = "RENDERED"
        st.update(step="first", t=now)
        return POLL
    s = session()
    if s is not None and s.error is not None:
        report(f"viewport: error: {s.error}")
        bpy.ops.wm.quit_blender()
        return None
    if st["step"] == "first":
        f = frame_of(1)
        if f is None:
            return POLL
        report(f"viewport: first image {now - st['t']:.2f} s after switching to Rendered "
               f"({f.pixels.shape[1]}x{f.pixels.shape[0]} px, {f.seconds:.2f} s after export)")
        st.update(step="shot_first", t_first=now)
        return 0.3
    if st["step"] == "shot_first":
        shoot(os.path.join(OUT, "viewport_first.png"), "VIEW_3D")
        st["step"] = "refined"
        return POLL
    if st["step"] == "refined":
        f = frame_of(s.generation)
        if f is None or not f.done:
            return POLL
        area, space = view()
        region = next(r for r in area.regions if r.type == "WINDOW")
        st.update(size=(region.width, region.height), refined=now - st["t"])
        report(f"viewport: refined image {now - st['t']:.2f} s after switching "
               f"({region.width}x{region.height} px)")
        st["step"] = "shot_refined"
        return 0.5
    if st["step"] == "shot_refined":
        shoot(os.path.join(OUT, "viewport_refined.png"), "VIEW_3D")
        area, space = view()
        st.update(step="moved", t=time.perf_counter(), generation=s.generation)
        space.region_3d.view_camera_offset = (0.05, 0.02)
        area.tag_redraw()
        return POLL
    if st["step"] == "moved":
        f = frame_of(st["generation"] + 1)
        if f is None:
            return POLL
        report(f"viewport: restart after moving the view {now - st['t']:.2f} s")
        mat = next(m for m in bpy.data.materials if m.users and m.node_tree is not None
                   and "Principled BSDF" in m.node_tree.nodes)
        st.update(step="edited", t=time.perf_counter(), generation=s.generation)
        mat.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (
            0.9, 0.2, 0.1, 1.0)
        return POLL
    if st["step"] == "edited":
        f = frame_of(st["generation"] + 1)
        if f is None:
            return POLL
        report(f"viewport: restart after a material edit {now - st['t']:.2f} s")
        area, space = view()
        space.shading.type = "SOLID"  # frees the viewport's engine, which stops its session
        st["step"] = "stopped"
        return POLL
    if st["step"] == "stopped":
        if any(not s.join(0) for s in list(addon_module("viewport").LIVE)):
            return POLL
        final_render_at_preview_settings(*st["size"], st["refined"])
        st.update(step="previews", queue=make_preview_materials())
        return 0.5
    if st["step"] == "previews":
        return preview_step(st)
    return None


def final_render_at_preview_settings(width, height, refined):
    scene = bpy.context.scene
    s = scene.mdlc
    for name, value in addon_module("properties").PREVIEW.items():
        setattr(s, name, min(getattr(s, name), value) if name != "error_ratio"
                else max(s.error_ratio, value))
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    t = time.perf_counter()
    bpy.ops.render.render()
    seconds = time.perf_counter() - t
    report(f"viewport: F12 at preview settings, {width}x{height} px: {seconds:.2f} s; the "
           f"refined viewport took {refined:.2f} s ({refined / seconds:.2f}x)")


def make_preview_materials():
    """Diffuse, metal and glass Principled materials, not yet previewed."""
    out = []
    for name, settings in (("diffuse", {"Base Color": (0.8, 0.3, 0.1, 1.0), "Roughness": 0.5}),
                           ("metal", {"Base Color": (0.9, 0.6, 0.3, 1.0), "Metallic": 1.0,
                                      "Roughness": 0.3}),
                           ("glass", {"Transmission Weight": 1.0, "Roughness": 0.0,
                                      "IOR": 1.45})):
        mat = bpy.data.materials.new(f"preview_{name}")
        mat.use_nodes = True
        bsdf = mat.node_tree.nodes["Principled BSDF"]
        for socket, value in settings.items():
            bsdf.inputs[socket].default_value = value
        out.append((name, mat))
    return out


def preview_step(st):
    """Generate each material's preview with the scene's engine (MDLC),
    wait for its pixels, save it."""
    queue = st["queue"]
    if "current" not in st:
        if not queue:
            for line in results:
                print("RESULT", line)
            bpy.ops.wm.quit_blender()
            return None
        name, mat = queue.pop(0)
        engine = addon_module("engine")
        engine.last_render["stats"] = None
        st.update(current=(name, mat), t=time.perf_counter())
        with bpy.context.temp_override(id=mat):
            bpy.ops.ed.lib_id_generate_preview()
        return POLL
    name, mat = st["current"]
    preview = mat.preview
    w, h = preview.image_size
    if w * h == 0:
        return POLL
    pixels = np.empty(w * h * 4, np.float32)
    preview.image_pixels_float.foreach_get(pixels)
    stats = addon_module("engine").last_render.get("stats")
    if not pixels[3::4].any() or stats is None:
        if time.perf_counter() - st["t"] > 120:
            report(f"preview {name}: no image after 120 s")
            del st["current"]
        return POLL
    seconds = time.perf_counter() - st["t"]
    image = bpy.data.images.new(f"shot_{name}", w, h, alpha=True)
    image.pixels.foreach_set(pixels)
    image.filepath_raw = os.path.join(OUT, f"preview_{name}.png")
    image.file_format = "PNG"
    image.save()
    report(f"preview {name}: {w}x{h} px by MDLC ({stats.width}x{stats.height} rendered) "
           f"in {seconds:.2f} s")
    del st["current"]
    return POLL


os.makedirs(OUT, exist_ok=True)
bpy.app.timers.register(step, first_interval=2.0)
