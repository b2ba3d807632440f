"""MDLC against the exact sum over the same gather and light points in
fog and smoke (the scenes of core/tests/test_volume.py, 24x18 pixels, 8
eye samples, 8 volume samples): the share of pixels within 2x the error
ratio, the 99th percentile and mean of the relative error, cut size
against all pairs, gather points per pixel. Prints one line per scene.

    PYTHONPATH=core:core/tests python tools/bench_volume.py
"""
import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(REPO, "core"), os.path.join(REPO, "core", "tests")]

import numpy as np  # noqa: E402

import test_volume as tv  # noqa: E402
from checks import relative_errors, render_pair  # noqa: E402


def smoke_corner(lights):
    """The corner scene with a smoke grid instead of its fog box."""
    sc = tv.fog_corner(0.0, lights)
    sc.media, sc.materials = sc.media[:0], sc.materials[:-1]
    sc.meshes, sc.instances = sc.meshes[:-1], sc.instances[:-1]
    tv.add_grid_medium(sc, tv.fog(0.3, 3.0, 0.5),
                       tv.grid_over((-1.5, -1.5, 0.0), (0.5, 0.5, 2.0), tv.smoke()))
    return sc


SCENES = {"fog box, spot shaft": lambda: tv.fog_corner(0.0, 0),
          "fog box, g = 0.6": lambda: tv.fog_corner(0.6, 0),
          "fog box, 600 point lights": lambda: tv.fog_corner(0.0, 600),
          "smoke grid": lambda: smoke_corner(0),
          "smoke grid, 400 point lights": lambda: smoke_corner(400)}


def main():
    for name, build in SCENES.items():
        cut, exact = render_pair(build(), "MDLC", 8)
        err = relative_errors(cut, exact)
        s = cut.stats
        print(f"{name}: within 2x ratio {100 * np.mean(err <= 0.04):.2f}%, p99 "
              f"{100 * np.quantile(err, 0.99):.2f}%, mean {100 * err.mean():.3f}%, cut per pixel "
              f"{s.cut_per_pixel:.0f} of {s.pairs_per_pixel:.0f} pairs, gather points per pixel "
              f"{s.gather_points / s.pixels:.0f}, light points {s.light_points}")


if __name__ == "__main__":
    main()
