"""Scenes that provoke the known failure modes of lightcuts and VPLs: a
glossy floor under many lights, VPLs next to a surface, a light almost
touching a wall, a dark region beside a bright one. Each must stay finite,
stay within its error bound of the exact sum over the same light points,
and respect the maximum cut."""
import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.light_tree import LUMINANCE
from mdlc_core.lightcuts import CutSettings
from mdlc_core.vpl import VPLSettings
from scenes import box, look_at, many_lights_scene, translate


def corner_scene():
    """A floor meeting a wall, seen into the corner; a point light 1 mm
    from the wall, a bright spot on one side and a dark, shadowed side."""
    cam = m.Camera(matrix=look_at((2.5, -3.0, 1.5), (0, 0.5, 0.3)), width=24, height=18)
    sc = m.Scene(camera=cam)
    sc.meshes += [box((-3, -3, -1), (3, 3, 0), "floor"), box((-3, 1, 0), (3, 1.2, 3), "wall"),
                  box((0.2, -0.5, 0), (1.2, 0.5, 1.5), "pillar")]
    sc.materials.append(m.Material("white", np.full(3, 0.8, np.float32)))
    for i in range(3):
        sc.instances.append(m.Instance(i, np.eye(4), np.array([0])))
    sc.lights.append(m.Light("touch", "POINT", np.ones(3), 50.0, translate(-0.5, 0.999, 0.5)))
    sc.lights.append(m.Light("bright", "SPOT", np.ones(3), 2000.0, translate(-1.5, -0.5, 2.5),
                             spot_size=0.5, spot_blend=0.0))
    # 64 area points: enough light points for the lightcut to be used at all.
    sc.lights.append(m.Light("panel", "AREA", np.ones(3), 5.0, translate(1.5, -1.0, 2.8),
                             size=0.6))
    return sc


def check_against_exact(scene, spp=4, **settings):
    out = {}
    for method in ("LIGHTCUTS", "EXACT"):
        out[method] = m.render(scene, m.RenderSettings(method=method, pixel_samples=spp,
                                                       **settings))
    cuts, exact = out["LIGHTCUTS"], out["EXACT"]
    for img in (cuts.combined, cuts.error_bound, cuts.cut_size):
        assert np.isfinite(img).all()
    la, lb = cuts.combined[..., :3] @ LUMINANCE, exact.combined[..., :3] @ LUMINANCE
    assert (la <= lb + cuts.error_bound[..., 0] * la * 1.001 + 1e-6).all()
    return cuts, exact


def test_light_touching_a_wall_and_a_dark_side():
    cuts, exact = check_against_exact(corner_scene())
    la = cuts.combined[..., :3] @ LUMINANCE
    assert la.max() > 20 * np.median(la[la > 0])  # a bright spot beside dark areas
    assert cuts.stats.max_cut <= 1000


def test_vpls_next_to_surfaces():
    """VPLs on the floor right at the wall: the clamp keeps them finite; the
    lightcut stays within its bound of the exact sum with the same clamp,
    and the clamp only removes light (darker than a tiny clamp)."""
    scene = corner_scene()
    vpl = VPLSettings(paths=3000, bounces=2, clamp=0.05)
    cuts, exact = check_against_exact(scene, indirect=vpl)
    assert cuts.stats.vpls > 1000
    tiny = m.render(scene, m.RenderSettings(method="EXACT", pixel_samples=4,
                                            indirect=VPLSettings(paths=3000, bounces=2,
                                                                 clamp=0.001)))
    assert exact.combined[..., :3].sum() <= tiny.combined[..., :3].sum()


@pytest.mark.parametrize("max_cut", [50, 1000])
def test_glossy_floor_under_many_lights(max_cut):
    scene = many_lights_scene(3000, 20, 15, glossy=True, low=0.05)
    cuts, exact = check_against_exact(scene, cut=CutSettings(max_cut=max_cut))
    assert cuts.stats.max_cut <= max_cut
    if max_cut == 1000:
        err = np.abs(cuts.combined[..., :3] @ LUMINANCE - exact.combined[..., :3] @ LUMINANCE)
        assert np.quantile(err / (exact.combined[..., :3] @ LUMINANCE + 1e-3), 0.99) < 0.06
