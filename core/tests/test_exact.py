"""The vectorised exact integrator against a plain per-pair loop, and the
tracer's robustness (origin offsets, occlusion, degenerate input)."""
import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.cuts.exact import shade_exact
from mdlc_core.cuts.arrays import gather_points, light_arrays
from mdlc_core.cuts.pair_terms import pair_terms
from mdlc_core.gather.points import ShadingPoints
from mdlc_core.lights.scene_lights import discretise_lights
from mdlc_core.settings import LightSampling, VPLSettings
from mdlc_core.trace.geometry import build_geometry
from mdlc_core.trace.tracer import Tracer, offset_origins
from scenes import corner_scene, floor_scene, plane, translate


def occluder_scene():
    sc = floor_scene(0.6)
    sc.meshes.append(plane(0.6, name="blocker"))
    sc.instances.append(m.Instance(1, translate(0.1, 0, 0.8), np.array([0])))
    spot = translate(0.5, 0.2, 2.0)
    sc.lights += [
        m.Light("p", "POINT", np.array([1, 0.5, 0.2]), 80.0, translate(-0.3, 0.1, 1.5), radius=0.1),
        m.Light("s", "SPOT", np.ones(3), 200.0, spot, spot_size=1.2, spot_blend=0.5),
        m.Light("a", "AREA", np.array([0.2, 0.4, 1.0]), 40.0, translate(0, -0.4, 1.2),
                shape="ELLIPSE", size=0.5, size_y=0.3),
        m.Light("sun", "SUN", np.ones(3), 1.5, np.eye(4), angle=0.1),
    ]
    return sc


@pytest.mark.parametrize("glossy", [False, True])
def test_vectorised_sum_equals_per_pair_loop(glossy):
    sc = occluder_scene()
    g = build_geometry(sc)
    tracer = Tracer(g, sc.meshes)
    lights = discretise_lights(sc.lights, LightSampling(area=8, sphere=4, sun=4))
    rng = np.random.default_rng(3)
    n = 40
    pos = np.c_[rng.uniform(-0.8, 0.8, (n, 2)), np.zeros(n)]
    normal = np.tile([0.0, 0, 1], (n, 1))
    wo = rng.normal(size=(n, 3))
    wo[:, 2] = np.abs(wo[:, 2]) + 0.2
    wo /= np.linalg.norm(wo, axis=1, keepdims=True)
    coef = rng.uniform(0.01, 0.2, (n, 3 if glossy else 1, 3))
    points = ShadingPoints(pos, normal, normal, wo, rng.uniform(0.05, 0.5, n), coef)
    gp, lp = gather_points(points), light_arrays(lights)
    fast = shade_exact(points, lp, tracer).radiance
    slow = np.zeros((n, 3))
    for j in range(n):
        for i in range(len(lights)):
            t, w, d = pair_terms(gp, np.array([j]), lp, np.array([i]), points.lobes)
            if t.max() <= 0:
                continue
            o = offset_origins(pos[j:j + 1], normal[j:j + 1], w)
            if not tracer.occluded(o, w, d * (1 - 1e-6) - 1e-6)[0]:
                slow[j] += (coef[j] * t[0][:, None]).sum(axis=0) * lights.intensity[i]
    assert fast == pytest.approx(slow, rel=1e-9, abs=1e-12)
    assert (fast.sum(axis=1) > 0).sum() > n // 2  # most points are lit


def test_blocker_casts_a_shadow():
    sc = floor_scene(0.5, ortho_scale=3.0, width=32, height=32)
    sc.meshes.append(plane(0.5, name="blocker"))
    sc.instances.append(m.Instance(1, translate(0, 0, 1.0), np.array([0]), visible_camera=False))
    sc.lights.append(m.Light("p", "POINT", np.ones(3), 100.0, translate(0, 0, 2)))
    out = m.render(sc, m.RenderSettings(method="EXACT", eye_samples=1))
    img = out.combined[..., 0]
    assert img[16, 16] == 0.0 and img[16, 1] > 0.0


@pytest.mark.parametrize("scale", [1e-3, 1.0, 1e4])
def test_no_self_shadowing_at_any_scale(scale):
    """Shadow rays leaving a surface at grazing angles do not hit it again."""
    sc = floor_scene(0.5)
    sc.meshes[0] = plane(40.0 * scale)
    sc.camera.matrix = translate(0.3 * scale, 0.2 * scale, 10 * scale)
    sc.camera.ortho_scale = 4 * scale
    sc.camera.clip_start, sc.camera.clip_end = 0.01 * scale, 100 * scale
    sc.lights.append(m.Light("p", "POINT", np.ones(3), 100.0 * scale ** 2,
                             translate(15 * scale, 0, 0.05 * scale)))
    out = m.render(sc, m.RenderSettings(method="EXACT", eye_samples=1))
    lit = out.combined[..., 0]
    assert (lit > 0).all()


def test_degenerate_and_mirrored_geometry():
    sc = floor_scene(0.5)
    bad = plane(1.0)
    bad.positions = bad.positions.copy()
    bad.positions[0] = np.nan
    bad.positions[2] = bad.positions[3]
    sc.meshes.append(bad)
    sc.instances.append(m.Instance(1, translate(0, 0, 1), np.array([0])))
    mirror = np.diag([-1.0, 1, 1, 1])
    sc.instances.append(m.Instance(0, mirror, np.array([0])))
    g = build_geometry(sc)
    assert g.dropped_triangles == 2
    assert np.isfinite(g.vertices).all()
    # The mirrored floor keeps its geometric normal on the side of its shading normals.
    mirrored = g.tri_instance == 2
    dots = np.einsum("ij,ij->i", g.geometric_normals[mirrored], g.corner_normals[mirrored, 0])
    assert (dots > 0.99).all()


@pytest.mark.parametrize("method", ["EXACT", "LIGHTCUTS", "MDLC"])
def test_shadow_ray_count_matches_the_pass(method):
    """The tracer's shadow-ray counter (updated from every band thread)
    equals the Shadow Rays pass summed over the pixels."""
    out = m.render(corner_scene(), m.RenderSettings(method=method, eye_samples=4, exact_below=0,
                                                    indirect=VPLSettings(paths=2000, bounces=2)))
    assert out.stats.shadow_rays > 100_000
    assert out.stats.shadow_rays == int(out.shadow_rays.astype(np.float64).sum())
    # The statistics time the queries per kind of ray (the VPL paths' too)
    # within the light sum's thread time, and report the process's peak memory.
    seconds = out.stats.ray_seconds
    assert 0 < seconds["shadow"] < out.stats.core_seconds["lights_sum"]
    assert seconds["camera"] > 0 and seconds["light"] > 0
    assert out.stats.peak_memory > 2 ** 26
