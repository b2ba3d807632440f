"""Screenshots of one editor of a real Blender window under Xvfb, through
xwd and netpbm (Blender's own screenshot reads black from software
OpenGL under Xvfb). Used by the lane's Blender scripts."""
import subprocess

import bpy


def largest_area(kind: str):
    """(window, area): the window's largest editor of this type."""
    window = bpy.context.window_manager.windows[0]
    area = max((a for a in window.screen.areas if a.type == kind),
               key=lambda a: a.width * a.height)
    return window, area


def shoot(path: str, kind: str):
    """Save the largest editor of type `kind` (e.g. 'PROPERTIES') as a PNG."""
    window, area = largest_area(kind)
    top = window.height - (area.y + area.height)
    subprocess.run(f"xwd -root -silent | xwdtopnm 2>/dev/null | pnmcut -left {area.x} "
                   f"-top {top} -width {area.width} -height {area.height} | pnmtopng > {path}",
                   shell=True, check=True)
