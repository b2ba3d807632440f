"""Light groups: every method splits the image into the light of each
group (lights, emissive instances, the world; direct, indirect and seen
directly) from the same sum. The groups add up to Combined, the exact
sum's groups are exact, and the cut's groups match them: each pair's
estimate counts in its light representative's group, which is unbiased
per group."""
from dataclasses import replace

import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.settings import VPLSettings
from scenes import add_glowing_box, corner_scene

SETTINGS = m.RenderSettings(eye_samples=4, indirect=VPLSettings(paths=1000, bounces=2))


def grouped_scene():
    """The corner scene: the point and spot lights in group A, the area
    light in B, a glowing box (seen directly) in A, the world in W; group
    Z has nothing."""
    sc = corner_scene()
    sc.lights = [replace(sc.lights[2], lightgroup="B"), replace(sc.lights[0], lightgroup="A"),
                 replace(sc.lights[1], lightgroup="A")]
    add_glowing_box(sc, lightgroup="A")
    sc.world_color = np.full(3, 0.05)
    sc.world_lightgroup = "W"
    sc.light_groups = ["A", "B", "W", "Z"]
    return sc


@pytest.fixture(scope="module")
def renders():
    sc = grouped_scene()
    return {method: m.render(sc, replace(SETTINGS, method=method))
            for method in ("EXACT", "MDLC", "LIGHTCUTS")}


@pytest.mark.parametrize("method", ["EXACT", "MDLC", "LIGHTCUTS"])
def test_groups_add_up_to_combined(renders, method):
    out = renders[method]
    assert out.light_groups.shape == out.combined.shape[:2] + (4, 3)
    assert not out.stats.nonfinite
    total = out.light_groups.sum(axis=2)
    rgb = out.combined[..., :3]
    assert np.abs(total - rgb).max() <= 1e-3 * rgb.mean()
    assert not out.light_groups[:, :, 3].any()  # an empty group stays black
    for k in range(3):
        assert out.light_groups[:, :, k].mean() > 0.01 * rgb.mean()


@pytest.mark.parametrize("method", ["MDLC", "LIGHTCUTS"])
def test_cut_groups_match_the_exact_groups(renders, method):
    exact, cut = renders["EXACT"].light_groups, renders[method].light_groups
    for k in range(3):
        e, c = exact[:, :, k], cut[:, :, k]
        energy = c.sum() / e.sum()
        err = np.abs(c - e).mean() / e.mean()
        print(f"\n{method} group {k}: energy {energy:.4f}, mean error {100 * err:.2f}%")
        assert abs(energy - 1) < 0.03
        assert err < 0.08


def test_a_group_holds_its_own_light_only():
    """Group B alone (its light in the scene, the other lights and the
    glow and world emission removed) renders as the B pass of the full
    scene: the direct light of the area light, exactly summed."""
    sc = grouped_scene()
    direct = replace(SETTINGS, method="EXACT", indirect=VPLSettings(paths=0))
    full = m.render(sc, direct).light_groups[:, :, 1]
    sc.lights = sc.lights[:1]  # first, so that it is discretised as before
    sc.materials[1] = replace(sc.materials[1], emission=np.zeros(3, np.float32))
    sc.world_color = np.zeros(3)
    alone = m.render(sc, direct).combined[..., :3]
    np.testing.assert_allclose(full, alone, rtol=1e-4, atol=1e-6)
