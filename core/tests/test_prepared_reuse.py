"""Reusing a prepared scene after an edit (viewport updates, persistent
data): each edit rebuilds exactly the stages that read what it changed,
and the image is the one a fresh preparation renders, bit for bit."""
from dataclasses import replace

import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.settings import VPLSettings
from scenes import corner_scene, translate

SETTINGS = m.RenderSettings(eye_samples=2, indirect=VPLSettings(paths=300, bounces=2))


def _edited(kind):
    """A copy of the corner scene with one kind of edit; the stages the
    caller names as changed."""
    sc = corner_scene()
    if kind == "light":
        sc.lights[1] = replace(sc.lights[1], power=500.0)
        return sc, {"lights"}
    if kind == "transform":
        sc.instances[2] = replace(sc.instances[2], matrix=translate(-0.8, 0.0, 0.0))
        return sc, {"geometry"}
    if kind == "material":
        sc.materials[0] = replace(sc.materials[0], base_color=np.array([0.8, 0.2, 0.2],
                                                                       np.float32))
        return sc, {"materials"}
    if kind == "camera":
        sc.camera = replace(sc.camera, matrix=translate(0.3, 0.0, 0.0) @ sc.camera.matrix)
        return sc, set()
    raise ValueError(kind)


@pytest.fixture(scope="module")
def first():
    r = m.Renderer(corner_scene(), SETTINGS)
    r.render()
    return r


@pytest.mark.parametrize("kind, rebuilt", [
    ("light", {"lights"}), ("transform", {"geometry", "lights"}),
    ("material", {"materials", "lights"}), ("camera", set())])
def test_an_edit_rebuilds_what_reads_it_and_renders_as_fresh(first, kind, rebuilt):
    scene, changed = _edited(kind)
    again = m.Renderer(scene, SETTINGS, previous=first, changed=changed)
    assert again.prepared.rebuilt == rebuilt
    reused = {"geometry": again.tracer is first.tracer,
              "materials": again.materials is first.materials,
              "lights": again.lights is first.lights}
    assert reused == {stage: stage not in rebuilt for stage in reused}
    assert set(again.stats.seconds) == {
        name for stage in rebuilt for name in {"geometry": ("geometry", "bvh"),
                                               "materials": (),
                                               "lights": ("lights", "light_tree")}[stage]}
    fresh = m.Renderer(scene, SETTINGS).render()
    out = again.render()
    np.testing.assert_array_equal(out.combined, fresh.combined)
    base = first.render().combined
    assert np.abs(out.combined - base).max() > 0.01  # the edit shows


def test_changed_light_settings_rebuild_the_lights(first):
    more = replace(SETTINGS, indirect=replace(SETTINGS.indirect, paths=600))
    again = m.Renderer(corner_scene(), more, previous=first, changed=())
    assert again.prepared.rebuilt == {"lights"}
    assert again.stats.vpls > first.stats.vpls
    fewer = replace(SETTINGS, eye_samples=1, cut=replace(SETTINGS.cut, error_ratio=0.1))
    assert m.Renderer(corner_scene(), fewer, previous=first, changed=()).prepared.rebuilt == set()


def test_prepared_bytes_count_geometry_and_lights(first):
    g, lights = first.geometry, first.lights
    least = g.vertices.nbytes + g.triangles.nbytes + lights.position.nbytes
    assert least < first.prepared.nbytes() < 100 * least
