"""docs/viewport.md from the lines tools/lane_viewport.py printed in the
real-Blender lane (tools/blender_lane.sh runs both):

    python tools/viewport_doc.py LOG

LOG: the lane's output; its "RESULT ..." lines are the measurements."""
import sys

from provenance import write_doc, written_by

lines = [line.split("RESULT ", 1)[1].strip() for line in open(sys.argv[1])
         if line.startswith("RESULT ")]
if not lines:
    sys.exit(f"no RESULT lines in {sys.argv[1]}")
version = next((line.strip() for line in open(sys.argv[1]) if line.startswith("Blender ")),
               "Blender")
write_doc("viewport.md", [
    "# Rendered viewport and material previews", "",
    f"{written_by('tools/blender_lane.sh', [])}, in {version} (Debian's package, in a "
    "window on Xvfb with software OpenGL), the showcase scene. The 3D view is switched "
    "to Rendered shading in camera view; each time is wall time from the change (the "
    "switch, a move of the view, a material's colour edited) to the first image of the "
    "new state, or to the refined image (preview quality: properties.PREVIEW). The "
    "comparison renders the same size with F12 at the same settings in the same run.", "",
    *[f"- {line}" for line in lines], "",
    "The first image of each state is a coarse pass (about 6,000 pixels, one eye "
    "sample; after an edit, few light points); the refined pass follows at the view's "
    "full resolution and shows its finished bands over the coarse pass as it goes.", "",
    "| first image | refined |", "|---|---|",
    "| ![first](images/viewport_first.png) | ![refined](images/viewport_refined.png) |", "",
    "Material previews rendered by MDLC (Blender's preview scene, 128x128):", "",
    "| diffuse | metal | glass |", "|---|---|---|",
    "| ![diffuse](images/preview_diffuse.png) | ![metal](images/preview_metal.png) "
    "| ![glass](images/preview_glass.png) |", ""])
