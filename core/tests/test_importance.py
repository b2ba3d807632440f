"""Light where the camera looks (lights/importance.py): in a room lit
through a window, VPLs the camera sees and world directions through the
window, with the light unchanged (unbiased)."""
import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.lights import importance
from mdlc_core.lights.points import VPL_SOURCE
from mdlc_core.lights.world import WORLD_SOURCE
from mdlc_core.renderer.prepared import PreparedScene
from mdlc_core.settings import LightSampling, VPLSettings
from scenes import window_room


def _inside(p):
    return (np.abs(p[:, 0]) < 2) & (np.abs(p[:, 1]) < 1.5) & (p[:, 2] > -1e-3) & (p[:, 2] < 2.501)


def _settings(paths, on, seed=0, world=1024):
    return m.RenderSettings(method="MDLC", eye_samples=4, edge_samples=0, seed=seed,
                            lights=LightSampling(world=world, seed=seed, world_importance=on),
                            indirect=VPLSettings(paths=paths, bounces=2, clamp=0.02, seed=seed,
                                                 importance=on))


def test_importance_keeps_the_vpls_the_camera_sees():
    """Of the sun's paths one in twenty leaves a VPL inside the room; with
    importance the paths traced grow to make up (about 10x) and the VPLs
    inside grow as much, the VPLs in all about as many as without."""
    scene = window_room(sun=True)
    inside, counts, paths = {}, {}, {}
    for on in (False, True):
        p = PreparedScene(scene, _settings(20000, on))
        vpl = p.lights.source == VPL_SOURCE
        inside[on] = _inside(p.lights.position[vpl]).sum()
        counts[on] = vpl.sum()
        paths[on] = p.stats.light_paths
    assert paths[False] == 20000 and paths[True] > 5 * 20000
    assert inside[False] < 0.1 * counts[False]
    assert inside[True] > 5 * inside[False]
    assert 0.5 < counts[True] / counts[False] < 2.0


@pytest.mark.parametrize("sun", [True, False])
def test_importance_is_unbiased(sun):
    """The room's light with importance (world directions and VPLs, 20,000
    paths) over that without (200,000 paths, 8,192 world directions), the
    same eye samples (seed), three seeds: the same within 1.5% on average.
    (World points weighted by luminance alone with the guided choice: 1.58x
    under the world. The VPLs' 1 / p: test_thinning_keeps_each_vpl_on_average;
    here the VPLs the camera sees are kept with p near 1.)"""
    scene = window_room(sun=sun)
    ratios = []
    for seed in range(3):
        ref = m.render(scene, _settings(200000, False, seed, world=8192)).combined[..., :3]
        ours = m.render(scene, _settings(20000, True, seed)).combined[..., :3]
        assert np.isfinite(ours).all()
        ratios.append(ours.mean() / ref.mean())
    assert np.mean(ratios) == pytest.approx(1.0, abs=0.015)


def test_world_directions_through_the_window():
    """A point the camera sees has the sky through the window along 0.4%
    of the world's directions placed by luminance alone (a uniform white
    world), and along 3.8x as many guided by the pilot points (a quarter of
    the directions are still placed by luminance)."""
    scene = window_room(sun=False)
    seen = {}
    for on in (False, True):
        p = PreparedScene(scene, _settings(0, on))
        pilot = importance.pilot_points(p.camera, p.geometry, p.materials, p.tracer, 0)
        d = p.lights.position[p.lights.source == WORLD_SOURCE]
        x = np.repeat(pilot.position, len(d), axis=0)
        dirs = np.tile(d, (len(pilot), 1))
        free = ~p.tracer.occluded(x, dirs, np.full(len(x), np.inf))
        seen[on] = free.reshape(len(pilot), len(d)).mean()
    assert seen[True] > 3.0 * seen[False]


def test_thinning_keeps_each_vpl_on_average():
    """Each VPL's kept intensity is its own on average (kept with
    probability p, scaled by 1 / p), inside the room (p near 1) and
    outside (p at the floor, 1 in 20 kept)."""
    scene = window_room(sun=True)
    p = PreparedScene(scene, _settings(20000, False))
    vpl = p.lights.source == VPL_SOURCE
    pos, nrm, inten = (a[vpl] for a in (p.lights.position, p.lights.normal, p.lights.intensity))
    pilot = importance.pilot_points(p.camera, p.geometry, p.materials, p.tracer, 0)
    clamp2 = p.lights.min_distance2[vpl][0]
    phi = importance.contributions(pos, nrm, inten, pilot, clamp2, p.tracer, np.random.default_rng(0))
    target = importance.TARGET_SHARE * phi[phi > 0].mean()
    thin = importance.Thinning(pilot, clamp2, p.tracer, target, seed=1)
    scale = np.mean([thin(pos, nrm, inten) for _ in range(40)], axis=0)
    inside = _inside(pos)
    kept = np.mean([thin(pos, nrm, inten) > 0 for _ in range(4)], axis=0)
    assert kept[~inside].mean() < 0.1 and kept[inside].mean() > 0.5
    for part in (inside, ~inside):
        assert scale[part].mean() == pytest.approx(1.0, abs=0.03)


def test_importance_without_geometry():
    """Nothing to see but the world: no pilot points, the world as without
    importance (a uniform white world, radiance 1), no VPLs."""
    scene = m.Scene(camera=m.Camera(matrix=np.eye(4), width=8, height=6))
    scene.world_color = np.ones(3)
    out = m.render(scene, _settings(1000, True))
    assert np.isfinite(out.combined).all()
    assert out.combined[..., :3].mean() == pytest.approx(1.0, abs=1e-6)
    assert out.stats.vpls == 0
