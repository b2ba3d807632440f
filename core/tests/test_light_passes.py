"""Light passes (passes.py): the light of every method splits into
Cycles' diffuse, glossy and transmission passes, direct and indirect, from
the same sum. The slots add up to Combined with Emission and Environment;
divided by their colours and multiplied back they are Combined again; the
exact sum's slots are exact and the cut's match them (each lobe's
estimate counts in the pass of its representatives); under a uniform
white world the direct passes are the world's radiance (the colour passes
are the lobes' albedos)."""
from dataclasses import replace

import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.passes import LIGHT_PASSES, SLOTS, divide_even, light_pass_images
from mdlc_core.settings import VPLSettings
from scenes import add_glowing_box, box, corner_scene, floor_scene, look_at

SETTINGS = m.RenderSettings(eye_samples=4, indirect=VPLSettings(paths=1000, bounces=2),
                            light_passes=True)
SLOT = {name: k for k, name in enumerate(LIGHT_PASSES)}


def passes_scene():
    """The corner scene with a glossy white (Principled's default
    specular), the pillar a mirror, a glass block in front of the wall, a
    glowing box and a dim world."""
    sc = corner_scene()
    sc.materials[0] = replace(sc.materials[0], specular=0.04, roughness=0.4)
    sc.materials.append(m.Material("mirror", np.full(3, 0.9, np.float32), metallic=1.0,
                                   roughness=0.0))
    sc.materials.append(m.Material("glass", np.full(3, 0.95, np.float32), roughness=0.0,
                                   transmission=1.0))
    sc.instances[2] = replace(sc.instances[2], materials=np.array([1]))
    sc.meshes.append(box((-1.4, 0.2, 0.0), (-0.6, 0.6, 0.8)))
    sc.instances.append(m.Instance(len(sc.meshes) - 1, np.eye(4), np.array([2])))
    add_glowing_box(sc)
    sc.world_color = np.full(3, 0.05)
    return sc


@pytest.fixture(scope="module")
def renders():
    sc = passes_scene()
    return {method: m.render(sc, replace(SETTINGS, method=method))
            for method in ("EXACT", "MDLC", "LIGHTCUTS")}


@pytest.mark.parametrize("method", ["EXACT", "MDLC", "LIGHTCUTS"])
def test_passes_add_up_to_combined(renders, method):
    out = renders[method]
    assert out.light_passes.shape == out.combined.shape[:2] + (SLOTS, 3)
    assert not out.stats.nonfinite
    rgb = out.combined[..., :3]
    total = out.light_passes.sum(axis=2) + out.emission + out.environment
    assert np.abs(total - rgb).max() <= 1e-3 * rgb.mean()
    share = {name: out.light_passes[:, :, k].mean() / rgb.mean()
             for name, k in SLOT.items()}
    print("\n" + method + ": " + ", ".join(f"{k} {100 * v:.2f}%" for k, v in share.items()))
    for name in ("diffuse_direct", "diffuse_indirect", "glossy_direct", "glossy_indirect",
                 "transmission_indirect"):
        assert share[name] > 0.002, name
    # Light seen through a solid block takes two refractions: it is
    # indirect (as Cycles counts it).
    assert share["transmission_direct"] == 0.0
    assert 0 < out.emission.mean() and 0 < out.environment.mean()


@pytest.mark.parametrize("method", ["EXACT", "MDLC"])
def test_divided_passes_times_colour_are_the_light(renders, method):
    """What Blender gets (each pass over its colour) recombines as Cycles
    documents: (direct + indirect) x colour + emission + environment."""
    out = renders[method]
    images = light_pass_images(out)
    rebuilt = out.emission + out.environment
    for kind, color in enumerate((out.diffuse_color, out.glossy_color, out.transmission_color)):
        rebuilt = rebuilt + (images[LIGHT_PASSES[2 * kind]]
                             + images[LIGHT_PASSES[2 * kind + 1]]) * color
    rgb = out.combined[..., :3]
    assert np.abs(rebuilt - rgb).max() <= 1e-3 * rgb.mean()


@pytest.mark.parametrize("method", ["MDLC", "LIGHTCUTS"])
def test_cut_passes_match_the_exact_passes(renders, method):
    exact, cut = renders["EXACT"].light_passes, renders[method].light_passes
    for name in ("diffuse_direct", "diffuse_indirect", "glossy_direct", "glossy_indirect",
                 "transmission_indirect"):
        e, c = exact[:, :, SLOT[name]], cut[:, :, SLOT[name]]
        energy = c.sum() / e.sum()
        err = np.abs(c - e).mean() / e.mean()
        print(f"\n{method} {name}: energy {energy:.4f}, mean error {100 * err:.2f}%")
        assert abs(energy - 1) < 0.03, name
        assert err < 0.08, name


def test_without_vpls_nothing_is_indirect_but_what_mirrors_show():
    sc = passes_scene()
    out = m.render(sc, replace(SETTINGS, method="EXACT", indirect=VPLSettings(paths=0)))
    assert not out.light_passes[:, :, SLOT["diffuse_indirect"]].any()
    assert out.light_passes[:, :, SLOT["glossy_indirect"]].any()


def test_colour_passes_are_the_lobe_albedos():
    """A glossy grey floor seen at 73 degrees from its normal (where
    Schlick's white term counts) under a uniform white world (radiance 1,
    no occluder, no VPLs): the diffuse and glossy direct passes are the
    world's radiance, 1, wherever the lobes reflect it: the colours are
    what the lobes reflect of a uniform white surround."""
    sc = floor_scene(albedo=0.5, width=12, height=8, ortho_scale=2.0)
    sc.camera = replace(sc.camera, matrix=look_at((0.0, -10.0, 3.0), (0.0, 0.0, 0.0)))
    sc.materials[0] = replace(sc.materials[0], specular=0.08, roughness=0.5)
    sc.lights = []
    sc.world_color = np.ones(3)
    out = m.render(sc, m.RenderSettings(method="EXACT", eye_samples=4, light_passes=True))
    images = light_pass_images(out)
    for name in ("diffuse_direct", "glossy_direct"):
        mean = images[name].mean()
        print(f"\n{name}: {mean:.4f}")
        assert abs(mean - 1.0) < 0.03, name
    assert 0.02 < out.glossy_color.mean() < 0.5


def test_divide_even_follows_cycles():
    """Cycles' safe_divide_even_color: a black channel takes the other
    channels' mean ratio; a black colour gives black."""
    light = np.array([[1.0, 2.0, 3.0]] * 4)
    color = np.array([[0.0, 1.0, 1.0], [0.0, 0.0, 1.0], [1.0, 2.0, 0.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(divide_even(light, color),
                               [[2.5, 2.0, 3.0], [3.0, 3.0, 3.0], [1.0, 1.0, 1.0], [0, 0, 0]])
