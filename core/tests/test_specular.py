"""Eye rays through perfect mirrors and clear glass (gather points land on
the first rough surface): Fresnel factors against their closed forms."""
import numpy as np
import pytest

import mdlc_core as m

from scenes import box, centre, floor_scene, plane


def test_mirror_reflects_the_world_times_fresnel():
    """Looking straight down at a mirror (metallic, roughness 0, F0 = base
    colour) under a uniform world: the pixel is F0 x the world radiance
    (Schlick's factor at normal incidence); at roughness 0.3 it is glossy
    and lit by the world directions instead, not a mirror."""
    sc = floor_scene(0.5, width=8, height=8)
    sc.materials[0] = m.Material("mirror", np.array([0.9, 0.6, 0.3], np.float32),
                                 metallic=1.0, roughness=0.0)
    sc.world_color = np.array([0.2, 0.4, 0.8])
    out = m.render(sc, m.RenderSettings(eye_samples=4))
    assert centre(out)[:3] == pytest.approx([0.18, 0.24, 0.24], rel=1e-4)
    assert out.diffuse_color.max() == 0.0  # a mirror has no diffuse colour
    assert out.gather_points.max() == 0.0  # eye rays went on to the world
    sc.materials[0] = m.Material("rough metal", np.array([0.9, 0.6, 0.3], np.float32),
                                 metallic=1.0, roughness=0.3)
    rough = m.render(sc, m.RenderSettings(eye_samples=4))
    assert (rough.gather_points == 4).all()  # every eye ray ends on the metal
    # Lit by the world's light points through the GGX lobe: about F0 x the
    # world (single-scattering GGX loses a few percent at roughness 0.3).
    ratio = centre(rough)[:3] / np.array([0.18, 0.24, 0.24])
    assert (0.85 < ratio).all() and (ratio < 1.0).all()


def test_glass_slab_over_an_emitter():
    """A 1 cm clear glass slab (IOR 1.5) over an emissive floor seen head-on
    passes (1 - R) / (1 + R) of its radiance (R = 0.04, every internal
    reflection summed), tinted by the base colour at each refraction; eye
    rays choose reflection with probability R, so it holds on average."""
    sc = floor_scene(0.0, width=8, height=8, ortho_scale=0.2)
    sc.materials[0] = m.Material("glow", np.zeros(3, np.float32),
                                 emission=np.ones(3, np.float32))
    sc.meshes.append(box((-1, -1, 1.0), (1, 1, 1.01), "slab"))
    tint = np.array([1.0, 0.9, 0.8], np.float32)
    sc.materials.append(m.Material("glass", tint, transmission=1.0, roughness=0.0, ior=1.5))
    sc.instances.append(m.Instance(1, np.eye(4), np.array([1])))
    out = m.render(sc, m.RenderSettings(eye_samples=256))
    r = 0.04
    expected = tint ** 2 * (1 - r) ** 2 / (1 - r ** 2)  # the series of (white) inner reflections
    assert out.combined[..., :3].mean(axis=(0, 1)) == pytest.approx(expected, rel=0.01)


def test_bounce_limit_ends_black():
    """Two parallel mirrors facing each other: an eye ray between them would
    bounce forever; it ends black after the bounce limit instead of looping."""
    sc = floor_scene(0.5, width=4, height=4)
    sc.materials[0] = m.Material("mirror", np.ones(3, np.float32), metallic=1.0, roughness=0.0)
    sc.meshes.append(plane(40.0, z=9.0, name="ceiling"))
    sc.instances.append(m.Instance(1, np.eye(4), np.array([0])))
    sc.camera.matrix[2, 3] = 5.0  # between the two mirrors, looking down
    sc.camera.clip_start = 0.01
    sc.world_color = np.ones(3)
    out = m.render(sc, m.RenderSettings(eye_samples=1))
    assert out.combined[..., :3].max() == 0.0 and np.isfinite(out.combined).all()
