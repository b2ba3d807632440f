"""Light points against closed-form irradiance (Cycles' units): a Lambertian
floor of albedo a under each light type; outgoing radiance = a / pi * E."""
import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.lights.scene_lights import discretise_lights
from mdlc_core.settings import LightSampling
from scenes import centre, floor_scene, translate

A = 0.5


def render(sc, **sampling):
    return m.render(sc, m.RenderSettings(method="EXACT", eye_samples=4,
                                         lights=LightSampling(**sampling)))


def test_point_light_inverse_square():
    sc = floor_scene(A)
    sc.lights.append(m.Light("p", "POINT", np.ones(3), 100.0, translate(0, 0, 2)))
    got = centre(render(sc))
    assert got == pytest.approx(np.full(3, A / np.pi * 100 / (4 * np.pi * 4)), rel=2e-3)


@pytest.mark.parametrize("soft", [True, False])
def test_sphere_light(soft):
    """Soft falloff: E = P / (4 pi (d^2 + r^2)); a true sphere: P / (4 pi d^2)."""
    sc = floor_scene(A)
    sc.lights.append(m.Light("s", "POINT", np.ones(3), 100.0, translate(0, 0, 2), radius=0.2,
                             soft_falloff=soft, visible_camera=False))
    got = centre(render(sc, sphere=512))
    d2 = 4 + (0.2 ** 2 if soft else 0)
    assert got == pytest.approx(np.full(3, A / np.pi * 100 / (4 * np.pi * d2)), rel=5e-3)


def test_disk_area_light_on_axis():
    """Disk of radius R, radiance P / (pi A): E = P / (pi (d^2 + R^2)) on axis."""
    sc = floor_scene(A)
    sc.lights.append(m.Light("a", "AREA", np.ones(3), 50.0, translate(0, 0, 1.5), shape="DISK",
                             size=1.0))
    got = centre(render(sc, area=1024))
    assert got == pytest.approx(np.full(3, A / np.pi * 50 / (np.pi * (1.5 ** 2 + 0.25))), rel=5e-3)


def test_area_light_is_one_sided_and_seen_by_the_camera():
    """Facing away from the floor it lights nothing; the camera above sees
    its emitting side with radiance P / (pi A) (unless camera-invisible)."""
    sc = floor_scene(A)
    up = translate(0, 0, 1.5)
    up[:3, :3] = np.diag([1, -1, -1])  # emits along local -Z, now world +Z
    sc.lights.append(m.Light("a", "AREA", np.ones(3), 50.0, up, size=1.0, visible_camera=False))
    assert render(sc).combined[..., :3].max() == 0.0
    sc.lights[0].visible_camera = True
    assert centre(render(sc)) == pytest.approx(np.full(3, 50.0 / np.pi), rel=1e-6)


def test_sun_irradiance_and_angle():
    """Strength S in W/m^2 on a surface facing the sun, whatever its angle."""
    sc = floor_scene(A)
    tilt = np.eye(4)
    c, s = np.cos(0.5), np.sin(0.5)
    tilt[:3, :3] = [[1, 0, 0], [0, c, -s], [0, s, c]]  # sun 0.5 rad from zenith
    sc.lights.append(m.Light("sun", "SUN", np.ones(3), 3.0, tilt, angle=np.radians(10)))
    got = centre(render(sc, sun=256))
    assert got == pytest.approx(np.full(3, A / np.pi * 3.0 * np.cos(0.5)), rel=2e-3)


def test_spot_cone_and_blend():
    """Inside the cone a spot equals a point light of the same power; the
    blend region follows Cycles' smoothstep; outside it is dark."""
    from mdlc_core.cuts.pair_terms import spot_attenuation
    cos_half = np.cos(0.4)
    smooth = 1 / ((1 - cos_half) * 0.2)
    angles = np.array([0.0, 0.3, 0.39, 0.41])
    local = np.stack([np.sin(angles), np.zeros(4), -np.cos(angles)], axis=1)
    t = np.clip((np.cos(angles) - cos_half) * smooth, 0, 1)
    expect = t * t * (3 - 2 * t)
    assert spot_attenuation(local, cos_half, smooth) == pytest.approx(expect)
    assert expect[0] == 1 and expect[3] == 0

    sc = floor_scene(A)
    sc.lights.append(m.Light("s", "SPOT", np.ones(3), 100.0, translate(0, 0, 2),
                             spot_size=0.8, spot_blend=0.2))
    got = centre(render(sc))
    assert got == pytest.approx(np.full(3, A / np.pi * 100 / (4 * np.pi * 4)), rel=2e-3)


def test_unnormalized_light_power():
    """normalize=False: Cycles skips the 1/area, so an unnormalised area light
    of area A shines like a normalised one of power P * A."""
    sc = floor_scene(A)
    sc.lights.append(m.Light("a", "AREA", np.ones(3), 10.0, translate(0, 0, 3), size=0.5,
                             normalize=False))
    sc2 = floor_scene(A)
    sc2.lights.append(m.Light("a", "AREA", np.ones(3), 10.0 * 0.25, translate(0, 0, 3), size=0.5))
    assert centre(render(sc)) == pytest.approx(centre(render(sc2)), rel=1e-6)


def test_sphere_points_project_to_a_uniform_disk():
    """Seen from any direction, a sphere light's points cover a disk uniformly
    (Cycles samples the visible cap or a facing disk)."""
    from mdlc_core.sampling import projected_disk_ball
    p = projected_disk_ball(4096, seed=7)
    assert np.linalg.norm(p, axis=1).max() <= 1.0
    for axis in np.eye(3)[[0, 2]].tolist() + [[0.6, 0.0, 0.8]]:
        a = np.asarray(axis)
        lateral = np.linalg.norm(p - np.outer(p @ a, a), axis=1)
        for radius in (0.25, 0.5, 0.75):
            assert np.mean(lateral < radius) == pytest.approx(radius ** 2, abs=0.01)


def test_emissive_quad_equals_an_area_light():
    """A quad of emitted radiance L and area A lights the floor like a
    one-sided area light of power pi L A (and is seen with radiance L)."""
    from scenes import plane
    L, side, h = 4.0, 0.6, 1.2
    emitter = translate(0, 0, h)  # an area light emits along local -Z: down

    def scene_with(emissive):
        sc = floor_scene(A, ortho_scale=0.2)
        if emissive:
            sc.meshes.append(plane(side, name="lamp"))
            sc.materials.append(m.Material("lamp", np.zeros(3, np.float32),
                                           emission=np.full(3, L, np.float32)))
            sc.instances.append(m.Instance(1, emitter, np.array([1]), visible_camera=False))
        else:
            sc.lights.append(m.Light("a", "AREA", np.ones(3), np.pi * L * side ** 2, emitter,
                                     size=side, visible_camera=False))
        return sc

    lit = centre(render(scene_with(True), emission=1024))
    ref = centre(render(scene_with(False), area=1024))
    assert lit == pytest.approx(ref, rel=0.01)
    seen = floor_scene(A, ortho_scale=0.2)
    seen.meshes.append(plane(4.0, name="lamp"))
    seen.materials.append(m.Material("lamp", np.zeros(3, np.float32),
                                     emission=np.full(3, L, np.float32)))
    seen.instances.append(m.Instance(1, translate(0, 0, 1), np.array([1])))
    assert centre(render(seen)) == pytest.approx(np.full(3, L), rel=1e-6)


def test_uniform_world():
    """Under a uniform sky of radiance L an open floor gets E = pi L, so its
    radiance is albedo * L; eye rays that miss see L."""
    sc = floor_scene(A)
    sc.world_color = np.array([0.5, 1.0, 2.0])
    got = centre(render(sc, world=1024))
    assert got == pytest.approx(A * sc.world_color, rel=5e-3)
    sky = floor_scene(A)
    sky.instances.clear()
    sky.meshes.clear()
    sky.world_color = np.array([0.5, 1.0, 2.0])
    assert centre(render(sky)) == pytest.approx(sky.world_color, rel=1e-9)


def test_environment_map_importance_sampling():
    """A constant map lights like a uniform world; a map bright only in a
    band of the sky gives the band's irradiance, E = L * integral of cos."""
    sc = floor_scene(A)
    sc.world_color = np.array([1.0, 1.0, 1.0])
    sc.world_texture = m.Texture("flat", np.full((32, 64, 3), 0.7, np.float32))
    assert centre(render(sc, world=4096)) == pytest.approx(np.full(3, A * 0.7), rel=5e-3)
    band = np.zeros((32, 64, 3), np.float32)
    band[24:28] = 2.0  # rows 24-27 of 32 (bottom-up): zenith angles 22.5 to 45 degrees
    sc.world_texture = m.Texture("band", band, "Closest")
    t0, t1 = np.pi * (1 - 28 / 32), np.pi * (1 - 24 / 32)
    e = 2.0 * np.pi * (np.sin(t1) ** 2 - np.sin(t0) ** 2) / 2 * 2.0  # 2 pi int cos sin
    assert centre(render(sc, world=4096)) == pytest.approx(np.full(3, A / np.pi * e), rel=1e-2)


def test_point_counts_follow_power():
    """The brightest area light gets the user's count, a dimmer one its
    share; the points of each still carry the light's whole power."""
    bright = m.Light("a", "AREA", np.ones(3), 100.0, np.eye(4))
    dim = m.Light("b", "AREA", np.ones(3), 10.0, np.eye(4))
    off = m.Light("c", "AREA", np.ones(3), 0.0, np.eye(4))
    sun = m.Light("s", "SUN", np.ones(3), 0.01, np.eye(4), angle=0.1)
    points = discretise_lights([bright, dim, off, sun], LightSampling(area=64, sun=16))
    counts = np.bincount(points.source, minlength=4)
    assert list(counts) == [64, 7, 1, 16]  # the only sun is the brightest sun
    for i, light in enumerate((bright, dim)):
        total = points.intensity[points.source == i].sum(axis=0)
        assert np.allclose(total * np.pi, light.power)  # L A = P / pi, summed over points


def test_many_point_lights_discretised_together_as_one_by_one():
    """Static radius-0 point and spot lights are discretised in one batch:
    the same points, in the lights' order, as each light on its own
    (mixed with lights that keep their own path)."""
    from mdlc_core.lights.points import LightPoints
    from mdlc_core.lights.scene_lights import discretise_light, light_shares
    rng = np.random.default_rng(4)
    lights = []
    for i in range(60):
        mat = np.eye(4)
        mat[:3, :3] = np.linalg.qr(rng.normal(size=(3, 3)))[0] * rng.uniform(0.5, 2.0)
        mat[:3, 3] = rng.normal(size=3)
        kind = ("POINT", "SPOT", "SPOT", "AREA")[i % 4]
        lights.append(m.Light(f"l{i}", kind, rng.uniform(0, 1, 3), float(rng.uniform(1, 50)),
                              mat, radius=0.3 if i % 7 == 0 else 0.0,
                              spot_blend=float(rng.choice([0.0, 0.4])),
                              normalize=bool(i % 3)))
    sampling = LightSampling(area=8, sphere=4)
    got = discretise_lights(lights, sampling)
    share = light_shares(lights)
    want = LightPoints.concatenate([discretise_light(l, i, sampling, share[i])
                                    for i, l in enumerate(lights)])
    for name in LightPoints.__dataclass_fields__:
        assert np.array_equal(getattr(got, name), getattr(want, name)), name
