"""Screenshots of the Properties editor with MDLC selected, taken in a real
Blender with a window (tools/blender_lane.sh, under Xvfb, with xwd and
netpbm in the root):

    blender FILE.blend --python tools/lane_screenshots.py -- OUT_DIR

Saves OUT_DIR/ui_<tab>.png for the Render, Material, Light, World and
Camera tabs, then quits.
"""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lane_xwd import largest_area, shoot  # noqa: E402

OUT = sys.argv[sys.argv.index("--") + 1]
# (file name, Properties tab, object made active)
TABS = [("render", "RENDER", None), ("material", "MATERIAL", "Suzanne"),
        ("light", "DATA", "Spot"), ("world", "WORLD", None), ("camera", "DATA", "Camera")]


def properties_area():
    return largest_area("PROPERTIES")


def show(tab, name):
    scene = bpy.context.scene
    scene.render.engine = "MDLC"
    window, area = properties_area()
    if name is not None:
        ob = bpy.data.objects[name]
        bpy.context.view_layer.objects.active = ob
        for other in bpy.context.view_layer.objects:
            other.select_set(other == ob)
    area.spaces[0].context = tab
    area.tag_redraw()


queue = list(TABS)


def step():
    """Show a tab, wait for the redraw, shoot it; quit after the last."""
    if not queue:
        bpy.ops.wm.quit_blender()
        return None
    name, tab, ob = queue[0]
    if getattr(step, "shown", None) != name:
        show(tab, ob)
        step.shown = name
        return 1.0
    shoot(os.path.join(OUT, f"ui_{name}.png"), "PROPERTIES")
    print("screenshot", name)
    queue.pop(0)
    return 0.2


os.makedirs(OUT, exist_ok=True)
bpy.app.timers.register(step, first_interval=2.0)
