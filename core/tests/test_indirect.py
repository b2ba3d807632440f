"""Indirect light through VPLs: the integrating sphere, where every
diffuse bounce adds albedo^k times the direct light, and the clamp's bias."""
import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.lights.points import VPL_SOURCE
from mdlc_core.renderer.prepared import PreparedScene
from mdlc_core.settings import VPLSettings
from scenes import floor_scene, integrating_sphere, many_lights_scene, plane, translate
from test_mdlc import moving_scene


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


@pytest.mark.parametrize("bounces", [1, 2])
def test_compensation_restores_the_clamped_light(bounces):
    """In the integrating sphere a wide clamp (0.6 of the half-diagonal)
    removes 13% of the indirect light (c^2 / 8 R^2 of a sphere of radius
    R); the compensation points bring it back, to albedo^k per bounce k,
    with no bounce more than the paths (a compensation point at y adds
    one, so it sees VPLs of at most bounces - 1 hits)."""
    scene = integrating_sphere(0.5, width=24, height=24)
    settings = dict(method="MDLC", eye_samples=16)
    direct = m.render(scene, m.RenderSettings(**settings)).combined[..., :3].mean()
    expect = sum(0.5 ** k for k in range(1, bounces + 1))
    for compensation, lost in ((False, 1.0 - 0.6 ** 2 * 3 / 8), (True, 1.0)):
        vpl = VPLSettings(paths=20000, bounces=bounces, clamp=0.6, compensation=compensation)
        out = m.render(scene, m.RenderSettings(indirect=vpl, **settings))
        assert np.isfinite(out.combined).all()
        indirect = out.combined[..., :3].mean() / direct - 1.0
        assert indirect / expect == pytest.approx(lost, abs=0.006)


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


def _panel_over_floor(instants):
    """The sun straight down on a grey floor, a 2 m panel 1 m above it
    sliding from x = -3 to x = 3 over the instants (None: it stays at 0)."""
    scene = floor_scene(0.5)
    scene.meshes.append(plane(2.0, name="panel"))
    panel = m.Instance(1, translate(0, 0, 1), np.array([0]))
    scene.instances.append(panel)
    scene.lights.append(m.Light("sun", "SUN", np.ones(3), 3.0, np.eye(4), angle=0.0))
    if instants:
        scene.time_instants = instants
        panel.motion = np.stack([translate(x, 0, 1) for x in np.linspace(-3, 3, instants)])
    return scene


def _vpls(scene):
    settings = m.RenderSettings(method="EXACT", indirect=VPLSettings(paths=4000, bounces=1))
    lights = PreparedScene(scene, settings).lights
    vpl = lights.source == VPL_SOURCE
    return lights.position[vpl], lights.intensity[vpl], lights.time[vpl]


def test_vpls_untouched_by_motion_exist_always():
    """In a moving scene, a VPL whose path no moving geometry touches at any
    instant exists at every instant with the still scene's flux, and the
    others at their path's instant with T times it: here the floor outside
    the panel's swept shadow is always lit the same, and inside it (and on
    the panel) the VPLs are per instant."""
    instants = 4
    _, still_i, _ = _vpls(_panel_over_floor(None))
    one = still_i[0]
    assert np.allclose(still_i[still_i.sum(1) > 0.9 * one.sum()], one)  # floor VPLs
    pos, inten, time = _vpls(_panel_over_floor(instants))
    on_floor = pos[:, 2] < 0.5
    swept = (np.abs(pos[:, 0]) < 4.0) & (np.abs(pos[:, 1]) < 1.0)
    always = time < 0
    assert on_floor.sum() > 0.9 * len(pos)
    assert np.array_equal(always, on_floor & ~swept)
    assert np.allclose(inten[always], one)
    assert np.allclose(inten[~always & on_floor], instants * one)
    # The swept floor strip: a VPL at one instant lies outside that instant's shadow.
    centre = np.linspace(-3, 3, instants)[time[~always & on_floor]]
    x = pos[~always & on_floor, 0]
    assert (np.abs(x - centre) > 1.0).all()


def test_indirect_light_of_a_moving_box_is_the_mean_over_instants():
    """The VPLs of a moving scene (always ones and per-instant ones) give the
    indirect light of the mean of the still images at each instant, within
    noise (5%; measured 2.2% off, seed-to-seed spread about 2%). Dropping
    the per-instant VPLs (9% of the VPL flux here) measures 18% off, the
    always ones at T times their flux 244%."""
    instants, size = 4, (16, 12)

    def indirect(scene):
        total = m.render(scene, m.RenderSettings(method="EXACT", eye_samples=32, indirect=VPLSettings(
            paths=20000, bounces=2, clamp=0.2))).combined[..., :3].sum()
        return total - m.render(scene, m.RenderSettings(method="EXACT", eye_samples=32)
                                ).combined[..., :3].sum()

    stills = []
    for t in range(instants):
        sc = moving_scene(100, *size, instants)
        box = sc.instances[2]
        box.matrix, box.motion = box.motion[t], None
        sc.time_instants = 1
        stills.append(indirect(sc))
    assert indirect(moving_scene(100, *size, instants)) == pytest.approx(np.mean(stills), rel=0.05)
