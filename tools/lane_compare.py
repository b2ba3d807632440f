"""The bpy-module side of tools/blender_lane.sh: render scenes/showcase.py
at W x H with MDLC in this bpy, and compare with an EXR the real Blender
rendered of the same script's scene.

    python tools/lane_compare.py REAL.exr W H    # prints the mean relative difference
"""
import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(REPO, "blender_tests"), os.path.join(REPO, "scenes"),
                os.path.join(REPO, "core")]

import numpy as np  # noqa: E402

import harness  # noqa: E402
import showcase  # noqa: E402


def main():
    real_path, w, h = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    harness.factory_scene()
    scene = showcase.build((w, h))
    ours = harness.render_mdlc(scene, eye_samples=scene.mdlc.eye_samples,
                               indirect_paths=scene.mdlc.indirect_paths)["Combined"]
    real = harness.read_exr(real_path)["Combined"]
    if real.shape != ours.shape:
        raise SystemExit(f"sizes differ: {real.shape} against {ours.shape}")
    err = harness.relative_error(real, ours)
    print(f"real Blender against bpy {harness.bpy.app.version_string}: mean relative "
          f"difference {100 * err:.4f}% (RGB sums {real[..., :3].sum():.2f} and "
          f"{ours[..., :3].sum():.2f})")
    sys.exit(0 if err < 0.001 else 1)


if __name__ == "__main__":
    main()
