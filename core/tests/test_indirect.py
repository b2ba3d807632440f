"""Indirect light through VPLs: the integrating sphere, where every
diffuse bounce adds albedo^k times the direct light, and the clamp's bias."""
import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.settings import VPLSettings
from scenes import integrating_sphere, many_lights_scene


def mean_radiance(scene, method="LIGHTCUTS", **vpl):
    out = m.render(scene, m.RenderSettings(method=method, eye_samples=4,
                                           indirect=VPLSettings(**vpl)))
    assert np.isfinite(out.combined).all()
    return out.combined[..., :3].mean(), out.stats


@pytest.mark.parametrize("bounces", [1, 3])
@pytest.mark.parametrize("method", ["EXACT", "LIGHTCUTS"])
def test_integrating_sphere(bounces, method):
    albedo = 0.5
    scene = integrating_sphere(albedo)
    direct, _ = mean_radiance(scene, method)
    total, stats = mean_radiance(scene, method, paths=5000, bounces=bounces, clamp=0.02)
    expect = sum(albedo ** k for k in range(bounces + 1))
    assert total / direct == pytest.approx(expect, rel=0.005)
    # Russian roulette on albedo 0.5: about half the paths survive each bounce.
    assert stats.vpls == pytest.approx(5000 * sum(albedo ** k for k in range(bounces)), rel=0.05)


def test_clamp_bias_grows_with_the_clamp():
    scene = integrating_sphere(0.5)
    direct, _ = mean_radiance(scene, "EXACT")
    ratios = [mean_radiance(scene, "EXACT", paths=3000, bounces=2, clamp=c)[0] / direct
              for c in (0.01, 0.2, 0.6)]
    assert ratios[0] == pytest.approx(1.75, rel=0.005)
    assert ratios[0] > ratios[1] > ratios[2]


def test_vpls_in_an_open_scene():
    """Light escaping an open scene: VPLs only where paths hit; the lightcut
    of VPLs stays close to the exact sum and finite everywhere."""
    scene = many_lights_scene(20, 16, 12)
    exact, stats = mean_radiance(scene, "EXACT", paths=2000, bounces=2)
    cuts, _ = mean_radiance(scene, "LIGHTCUTS", paths=2000, bounces=2)
    direct, _ = mean_radiance(scene, "EXACT")
    assert 0 < stats.vpls <= 4000
    assert exact > direct * 1.01
    assert cuts == pytest.approx(exact, rel=0.02)


def test_spot_light_flux_in_the_sphere():
    """A spot in the integrating sphere, aimed away from the camera: the
    camera sees only indirect light, albedo^k Phi / A per bounce, with the
    spot's flux Phi = P / (4 pi) x 2 pi (1 - cos half) (Cycles' spot does
    not renormalise its intensity to the cone)."""
    albedo, power, half = 0.5, 100.0, 0.4
    scene = integrating_sphere(albedo, power)
    aim = np.eye(4)
    aim[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]  # the spot looks along +Z
    scene.lights[0] = m.Light("s", "SPOT", np.ones(3), power, aim, spot_size=2 * half,
                              spot_blend=0.0)
    total, stats = mean_radiance(scene, "EXACT", paths=4000, bounces=2, clamp=0.02)
    flux = power / (4 * np.pi) * 2 * np.pi * (1 - np.cos(half))
    expect = albedo / np.pi * flux / (4 * np.pi) * (albedo + albedo ** 2)
    assert total == pytest.approx(expect, rel=0.01)
    assert stats.vpls > 4000  # every path starts inside the cone
