"""Scenes that provoke the known failure modes of lightcuts and VPLs: a
glossy floor under many lights, VPLs next to a surface, a light almost
touching a wall, a dark region beside a bright one. Each must stay finite,
stay within its error bound of the exact sum over the same light points
on both sides, and stop at the maximum cut it is given."""
import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.settings import CutSettings, VPLSettings
from checks import assert_within_bound, luminance, relative_errors, render_pair
from scenes import box, corner_scene, many_lights_scene

RATIO = CutSettings().error_ratio


@pytest.mark.parametrize("method", ["LIGHTCUTS", "MDLC"])
def test_light_touching_a_wall_and_a_dark_side(method):
    """Cuts end by the error criterion, not the size limit, and 99% of the
    pixels are within twice the error ratio of the exact sum."""
    settings = CutSettings(max_cut=4000)
    cuts, exact = render_pair(corner_scene(), method, cut=settings)
    assert_within_bound(cuts, exact)
    la = luminance(cuts)
    assert la.max() > 20 * np.median(la[la > 0])  # a bright spot beside dark areas
    assert cuts.stats.max_cut < settings.max_cut
    err = relative_errors(cuts, exact)
    print(f"\n{method}: p99 {100 * np.quantile(err, 0.99):.2f}%, max cut {cuts.stats.max_cut}")
    assert np.quantile(err, 0.99) <= 2 * RATIO


def test_vpls_next_to_surfaces():
    """VPLs on the floor right at the wall: the cut stays within its bound
    of the exact sum with the same clamp; the clamp takes the VPL spikes
    out (the brightest pixel falls) at a bounded cost in light."""
    scene = corner_scene()
    vpl = VPLSettings(paths=3000, bounces=2, clamp=0.05)
    cuts, exact = render_pair(scene, "LIGHTCUTS", indirect=vpl)
    assert cuts.stats.vpls > 1000
    assert_within_bound(cuts, exact)
    assert np.quantile(relative_errors(cuts, exact), 0.99) <= 2 * RATIO
    tiny = m.render(scene, m.RenderSettings(method="EXACT", eye_samples=4,
                                            indirect=VPLSettings(paths=3000, bounces=2,
                                                                 clamp=0.001)))
    clamped, unclamped = luminance(exact), luminance(tiny)
    lost = 1.0 - clamped.sum() / unclamped.sum()
    spike = ((unclamped - clamped) / np.maximum(unclamped, 1e-3)).max()
    print(f"\nclamp 0.05 against 0.001: {100 * lost:.2f}% of the light, "
          f"at most {100 * spike:.1f}% of a pixel")
    assert (clamped <= unclamped * (1 + 1e-6) + 1e-9).all()  # a clamp only removes light
    assert spike > 0.01 and 0.0 < lost < 0.05


def _thin_gap(scene):
    """A slab standing 1 cm in front of the corner scene's wall, the light
    that touches the wall between them."""
    scene.meshes.append(box((-1.5, 0.97, 0), (0.0, 0.99, 1.2), "slab"))
    scene.instances.append(m.Instance(len(scene.meshes) - 1, np.eye(4), np.array([0])))
    return scene


@pytest.mark.parametrize("gap", [False, True])
def test_compensation_next_to_surfaces_and_in_a_gap(gap):
    """The clamp's compensation where VPLs sit on the floor at the wall, a
    light touches the wall and (gap) a slab stands 1 cm from it: cut and
    exact sum (over the same compensation points) agree within the bound,
    cuts stay under their limit (in the gap, reach it no more often than
    without compensation: 33 and 35 pixels measured), and the compensated
    light is within 2% of the light with a clamp of 0.001, which the clamp
    alone misses by more."""
    scene = corner_scene()
    if gap:
        scene = _thin_gap(scene)
    vpl = VPLSettings(paths=3000, bounces=2, clamp=0.05, compensation=True)
    cut = CutSettings(max_cut=4000)
    cuts, exact = render_pair(scene, "MDLC", indirect=vpl, cut=cut)
    assert_within_bound(cuts, exact)
    assert np.quantile(relative_errors(cuts, exact), 0.99) <= 2 * RATIO
    at_limit = int((cuts.cut_size >= cut.max_cut).sum())
    if gap:  # the light 1 cm from both surfaces: some cuts end at the limit either way
        plain = m.render(scene, m.RenderSettings(
            method="MDLC", eye_samples=4, exact_below=0, cut=cut,
            indirect=VPLSettings(paths=3000, bounces=2, clamp=0.05)))
        assert at_limit <= 1.2 * int((plain.cut_size >= cut.max_cut).sum()) + 2
    else:
        assert at_limit == 0

    def total(**changed):
        settings = dict(dict(paths=3000, bounces=2, clamp=0.05), **changed)
        out = m.render(scene, m.RenderSettings(method="EXACT", eye_samples=4,
                                                indirect=VPLSettings(**settings)))
        assert np.isfinite(out.combined).all()
        return luminance(out).sum()
    full, clamped = total(clamp=0.001), total()
    print(f"\ngap {gap}: compensated {exact_sum(exact) / full:.4f}, "
          f"clamped {clamped / full:.4f} of clamp 0.001")
    assert exact_sum(exact) / full == pytest.approx(1.0, abs=0.02)
    if not gap:  # (in the gap, clamp 0.001's own VPL spikes make it a noisy reference)
        assert clamped / full < exact_sum(exact) / full - 0.005  # 0.9943 against 0.9996


def exact_sum(out):
    return luminance(out).sum()


@pytest.mark.parametrize("method, max_cut", [("LIGHTCUTS", 50), ("MDLC", 50),
                                             ("LIGHTCUTS", 1000), ("MDLC", 4000)])
def test_glossy_floor_under_many_lights(method, max_cut):
    """A glossy floor (roughness 0.05 on most lights) needs large cuts: at
    max_cut 50 the cuts stop at exactly 50 and the bound still holds; with
    room (1000 pairs per gather point, 4000 per pixel for MDLC's cuts of
    4 x 3000 pairs) the cuts end by the error criterion and are accurate."""
    scene = many_lights_scene(3000, 20, 15, glossy=True, low=0.05)
    cuts, exact = render_pair(scene, method, cut=CutSettings(max_cut=max_cut))
    assert_within_bound(cuts, exact)
    sizes = cuts.cut_size[..., 0]
    per_cut = sizes / np.maximum(cuts.gather_points[..., 0], 1) if method == "LIGHTCUTS" else sizes
    print(f"\n{method} {max_cut}: max cut {cuts.stats.max_cut}, "
          f"pixels at the limit {100 * (per_cut >= max_cut).mean():.1f}%")
    if max_cut == 50:  # every cut needs more
        assert cuts.stats.max_cut == 50
        if method == "MDLC":
            assert sizes.max() == 50 and (sizes == 50).mean() > 0.5
    else:
        assert cuts.stats.max_cut < max_cut
        err = relative_errors(cuts, exact)
        print(f"p99 {100 * np.quantile(err, 0.99):.2f}%")
        assert np.quantile(err, 0.99) <= 2 * RATIO
