"""Bad scenes give a clear message or a correct image: never a crash, a
hang, NaN/Inf, or a silent black frame."""
import numpy as np
import pytest

import bpy
import harness
from addon.passes import pass_name
import mdlc_core
from mdlc_core import parallel
from addon import engine as mdlc_engine


def render(scene, **kw):
    passes = harness.render_mdlc(scene, eye_samples=kw.pop("spp", 4), **kw)
    for name, arr in passes.items():
        assert np.isfinite(arr).all(), f"{name} has NaN or Inf"
    return passes


def messages():
    return " ".join(mdlc_engine.last_render["warnings"])


def test_no_camera(scene):
    scene.camera = None
    bpy.data.objects.remove(bpy.data.objects["Camera"])
    scene.render.engine = "MDLC"
    with pytest.raises(RuntimeError, match="(?i)camera"):
        bpy.ops.render.render()


def test_camera_inside_geometry(scene):
    scene.camera.location = (0, 0, 0)  # the cube's centre
    render(scene)
    assert "inside an object" in messages()


def test_zero_lights(scene):
    bpy.data.objects.remove(bpy.data.objects["Light"])
    p = render(scene)
    assert "no lights" in messages()
    assert p["Combined"][..., :3].max() == 0.0  # black, and the artist was told why


@pytest.mark.parametrize("energy, expect", [(0.0, "no lights"), (-50.0, "negative power")])
def test_zero_or_negative_energy(scene, energy, expect):
    bpy.data.objects["Light"].data.energy = energy
    render(scene)
    assert expect in messages()


def test_only_empty_mesh_is_an_error(scene):
    bpy.data.objects.remove(bpy.data.objects["Cube"])
    empty = bpy.data.objects.new("Empty", bpy.data.meshes.new("EmptyMesh"))
    scene.collection.objects.link(empty)
    scene.render.engine = "MDLC"
    with pytest.raises(RuntimeError, match="Nothing to render"):
        bpy.ops.render.render()


def test_empty_mesh_beside_others(scene):
    empty = bpy.data.objects.new("Empty", bpy.data.meshes.new("EmptyMesh"))
    scene.collection.objects.link(empty)
    p = render(scene)
    assert p["Combined"][..., :3].max() > 0.1


def test_nan_coordinates_and_zero_area_triangles(scene):
    me = bpy.data.objects["Cube"].data
    co = np.zeros(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    co[0] = np.nan
    co[1] = co[2]  # collapses the triangles between them
    me.vertices.foreach_set("co", co.ravel())
    me.update()
    p = render(scene)
    assert "NaN" in messages()
    assert p["Combined"][..., :3].max() > 0.1
    assert mdlc_engine.last_render["stats"].dropped_triangles > 0


def test_missing_image_texture_is_magenta(scene):
    scene.view_layers[0].use_pass_diffuse_color = True
    mat = bpy.data.objects["Cube"].active_material
    nodes = mat.node_tree.nodes
    tex = nodes.new("ShaderNodeTexImage")
    img = bpy.data.images.new("gone", 4, 4)
    img.source = "FILE"
    img.filepath = "//does/not/exist.png"
    tex.image = img
    mat.node_tree.links.new(tex.outputs["Color"], nodes["Principled BSDF"].inputs["Base Color"])
    p = render(scene)
    assert "could not be loaded" in messages()
    col = p[pass_name("DiffCol")][27, 48]
    # Magenta, dimmed only by what Principled's specular layer reflects.
    assert col[1] == 0 and col[0] == pytest.approx(col[2]) and 0.9 < col[0] <= 1.0


@pytest.mark.parametrize("res", [(1, 1), (8000, 1)])
def test_extreme_resolutions(scene, res):
    """Blender clamps sizes to at least 4 pixels; the image has the size
    Blender asks for."""
    scene.render.resolution_x, scene.render.resolution_y = res
    p = render(scene, spp=1)
    r = scene.render
    assert p["Combined"].shape[:2] == (r.resolution_y, r.resolution_x)
    assert r.resolution_x == max(4, res[0])


def test_cancel_stops_after_the_bands_in_flight(scene, monkeypatch):
    """What cancel promises: once test_break says stop, only the bands
    already queued or running finish (at most one per thread and one
    queued), the result is discarded and the render reports it was
    cancelled; counted in bands, not seconds."""
    scene.render.resolution_x, scene.render.resolution_y = 640, 360
    log = {"checks": 0, "started": 0, "bands": 0}
    band, bands = mdlc_core.Renderer._band, mdlc_core.Renderer._bands

    def should_stop(self):  # as if the user pressed Esc after two bands
        log["checks"] += 1
        return log["checks"] > 2

    def counted_band(self, px, py):
        log["started"] += 1
        return band(self, px, py)

    def counted_bands(self, pixels):
        out = bands(self, pixels)
        log["bands"] = len(out)
        return out

    monkeypatch.setattr(mdlc_engine.MDLCRenderEngine, "should_stop", should_stop)
    monkeypatch.setattr(mdlc_core.Renderer, "_band", counted_band)
    monkeypatch.setattr(mdlc_core.Renderer, "_bands", counted_bands)
    scene.render.engine = "MDLC"
    scene.mdlc.eye_samples = 256
    bpy.ops.render.render()
    assert mdlc_engine.last_render["error"] == "cancelled"
    assert log["checks"] == 3
    in_flight = parallel.THREADS + 1
    # Each of the 3 checks follows at least one finished band and at most
    # `in_flight`; after the last one only the bands in flight finish.
    assert 3 <= log["started"] <= 4 * in_flight
    assert log["bands"] > 10 * log["started"]  # most of the image was never rendered


def test_nan_from_the_core_is_reported(scene, monkeypatch):
    """A NaN the core produces (here injected into one pixel's radiance) is
    counted in the statistics and named in a warning; Blender gets 0 there,
    and the harness check every other test relies on catches it."""
    band = mdlc_core.Renderer._band

    def poisoned(self, px, py):
        out = band(self, px, py)
        if len(px) and px[0] == 0 and py[0] == 0:
            out.rgb[0] = np.nan
        return out

    monkeypatch.setattr(mdlc_core.Renderer, "_band", poisoned)
    scene.render.engine = "MDLC"
    scene.mdlc.eye_samples = 1
    p = harness.render_to_passes(scene, check_finite=False)
    assert mdlc_engine.last_render["stats"].nonfinite == {"combined": 3}
    assert "NaN or Inf in the Combined (3 values) pass" in messages()
    assert np.isfinite(p["Combined"]).all() and (p["Combined"][0, 0, :3] == 0).all()
    with pytest.raises(AssertionError, match="NaN or Inf"):
        harness.assert_core_finite()
