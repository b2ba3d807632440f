"""The exporter: instancing (each mesh once, materials per instance), ray
visibility, holdout, lights' colour temperature and exposure."""
import numpy as np
import pytest

import bpy
import harness
from addon.passes import pass_name
from addon.export import export_scene
from addon.export.light import light_color
from mdlc_core.scene import LUMINANCE


def floor_and_cube(scene):
    """The factory cube over a floor, camera and light above."""
    harness.add_floor(0.5, size=20.0)
    scene.view_layers[0].use_pass_diffuse_color = True
    return bpy.data.objects["Cube"]


def test_linked_duplicates_export_one_mesh_with_their_own_materials(scene):
    cube = bpy.data.objects["Cube"]
    red = harness.diffuse_material("Red", (1, 0, 0))
    for i in range(4):
        dup = cube.copy()  # shares the mesh
        dup.location = (3 * (i + 1), 0, 0)
        scene.collection.objects.link(dup)
        if i == 0:
            dup.material_slots[0].link = "OBJECT"
            dup.material_slots[0].material = red
    depsgraph = bpy.context.evaluated_depsgraph_get()
    core_scene, _, _ = export_scene(depsgraph)
    assert len(core_scene.meshes) == 1
    assert len(core_scene.instances) == 5
    names = {core_scene.materials[i.materials[0]].name for i in core_scene.instances}
    assert names == {"Material", "Red"}


def test_vertex_instances_keep_each_objects_material(scene):
    """Instancing two different objects from one parent must not reuse the
    first one's materials for the second."""
    bpy.data.objects.remove(bpy.data.objects["Cube"])
    parent_mesh = bpy.data.meshes.new("points")
    parent_mesh.from_pydata([(0, 0, 0), (3, 0, 0)], [], [])
    parent = bpy.data.objects.new("Parent", parent_mesh)
    scene.collection.objects.link(parent)
    parent.instance_type = "VERTS"
    colours = {}
    for name, col, loc in (("A", (1, 0, 0, 1), (0, 0, 0)), ("B", (0, 0, 1, 1), (0, 0, 3))):
        bpy.ops.mesh.primitive_cube_add(size=0.5, location=loc)
        ob = bpy.context.object
        ob.name = name
        ob.data.materials.append(harness.diffuse_material(name, col[:3]))
        ob.parent = parent
        colours[name] = col
    depsgraph = bpy.context.evaluated_depsgraph_get()
    core_scene, _, _ = export_scene(depsgraph)
    by_object = {}
    for inst in core_scene.instances:
        by_object.setdefault(inst.name, set()).add(core_scene.materials[inst.materials[0]].name)
    assert by_object["A"] == {"A"} and by_object["B"] == {"B"}


def _cube_pixels(p):
    """Pixels of the cube: its default Principled grey 0.8 is above 0.7 in
    DiffCol even after its specular layer's share; the floor is 0.5."""
    return p[pass_name("DiffCol")].min(axis=-1) > 0.7


def test_camera_invisible_object_still_casts_shadows(scene):
    cube = floor_and_cube(scene)
    ref = harness.render_mdlc(scene, eye_samples=4)
    cube.visible_camera = False
    hidden = harness.render_mdlc(scene, eye_samples=4)
    assert _cube_pixels(ref).sum() > 100 and _cube_pixels(hidden).sum() == 0
    bpy.data.objects.remove(cube)
    gone = harness.render_mdlc(scene, eye_samples=4)
    # Where the cube no longer hides the floor, its shadow still darkens it.
    assert hidden["Combined"][..., :3].sum() < 0.95 * gone["Combined"][..., :3].sum()


def test_shadow_invisible_object_casts_none(scene):
    cube = floor_and_cube(scene)
    ref = harness.render_mdlc(scene, eye_samples=4)["Combined"]
    cube.visible_shadow = False
    lit = harness.render_mdlc(scene, eye_samples=4)["Combined"]
    assert lit[..., :3].sum() > 1.05 * ref[..., :3].sum()


def test_holdout_cuts_a_hole(scene):
    cube = floor_and_cube(scene)
    ref = harness.render_mdlc(scene, eye_samples=4)
    cube_px = _cube_pixels(ref)
    inside = cube_px.copy()  # two pixels in from the silhouette: no floor samples
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            inside &= np.roll(np.roll(cube_px, dy, 0), dx, 1)
    cube.is_holdout = True
    p = harness.render_mdlc(scene, eye_samples=4)
    assert inside.sum() > 100
    assert np.all(p["Combined"][inside] == 0)


@pytest.mark.parametrize("temperature", [2700.0, 6500.0])
def test_light_colour_temperature_and_exposure(scene, temperature):
    light = bpy.data.objects["Light"].data
    light.color = (1.0, 0.5, 0.25)
    light.use_temperature = True
    light.temperature = temperature
    light.exposure = 1.5
    tint = np.array(light.temperature_color[:3])
    assert light_color(light) == pytest.approx(np.array([1.0, 0.5, 0.25]) * tint * 2 ** 1.5)
    # Blender's blackbody is normalised to unit Rec.709 luminance.
    assert tint @ LUMINANCE == pytest.approx(1.0, abs=2e-3)


def test_render_disabled_objects_are_not_rendered(scene):
    """The render depsgraph leaves out objects disabled for rendering."""
    from addon.engine import last_render
    floor_and_cube(scene)
    assert _cube_pixels(harness.render_mdlc(scene, eye_samples=1)).sum() > 100
    bpy.data.objects["Cube"].hide_render = True
    bpy.data.objects["Light"].hide_render = True
    p = harness.render_mdlc(scene, eye_samples=1)
    assert _cube_pixels(p).sum() == 0
    assert p["Combined"][..., :3].max() == 0.0
    assert any("no lights" in w for w in last_render["warnings"])


def test_unrendered_features_are_reported(scene):
    from addon.engine import last_render
    scene.camera.data.type = "ORTHO"
    scene.camera.data.dof.use_dof = True
    bpy.data.objects["Cube"].shadow_terminator_shading_offset = 0.2
    harness.render_mdlc(scene, eye_samples=1)
    said = " ".join(last_render["warnings"])
    assert "depth of field of orthographic" in said
    assert "Shading Offset is not rendered by MDLC (objects Cube)" in said


def test_shadow_terminator_offset_is_exported(scene):
    """Object > Shading > Shadow Terminator > Geometry Offset reaches the
    core per instance (Cycles' default 0.1)."""
    bpy.data.objects["Cube"].shadow_terminator_geometry_offset = 0.35
    core_scene, _, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    assert [i.shadow_terminator for i in core_scene.instances] == [pytest.approx(0.35)]


@pytest.mark.parametrize("smooth", [False, True])
def test_flat_faces_are_shaded_with_each_triangles_normal(smooth):
    """A non-planar quad, flat shaded: each of its triangles gets its own
    facet normal at its corners (as Cycles shades flat triangles), not
    Blender's polygon normal; smooth shaded, Blender's corner normals."""
    from addon.export.mesh import export_mesh
    me = bpy.data.meshes.new("bent")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (1, 1, 0.5), (0, 1, 0)], [], [(0, 1, 2, 3)])
    me.shade_smooth() if smooth else me.shade_flat()
    mesh = export_mesh(me, "bent")
    p = mesh.positions[mesh.triangles].astype(np.float64)
    facet = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    facet /= np.linalg.norm(facet, axis=1, keepdims=True)
    corner = mesh.corner_normals.astype(np.float64)
    assert not np.allclose(facet[0], facet[1], atol=1e-3)  # the quad is bent
    if smooth:
        assert not np.allclose(corner, facet[:, None, :], atol=1e-3)
    else:
        assert np.allclose(corner, facet[:, None, :], atol=1e-6)


def test_lights_of_versions_without_temperature_exposure_normalize():
    """Blender 4.3's lights have no use_temperature, temperature, exposure
    or normalize: the exporter reads Cycles' values for them (white, 0
    stops, normalised) instead of failing; with them (5.0) it uses them."""
    from types import SimpleNamespace
    from addon.export import compat
    old = SimpleNamespace(color=(1.0, 0.5, 0.25), type="POINT")
    assert light_color(old) == pytest.approx([1.0, 0.5, 0.25])
    assert compat.light_normalize(old) is True and compat.light_soft_falloff(old) is True
    new = bpy.data.lights.new("new", "POINT")
    new.color, new.exposure, new.normalize = (1.0, 0.5, 0.25), 1.0, False
    new.use_temperature, new.temperature = True, 3000.0
    tint = np.array(new.temperature_color[:3])
    assert light_color(new) == pytest.approx(2.0 * np.array([1.0, 0.5, 0.25]) * tint)
    assert compat.light_normalize(new) is False


def test_shadow_terminator_of_every_version():
    """Blender 4.3 keeps the shadow terminator in the object's Cycles
    settings, 5.0 on the object; neither: Cycles' defaults."""
    from types import SimpleNamespace
    from addon.export import compat
    old = SimpleNamespace(cycles=SimpleNamespace(shadow_terminator_geometry_offset=0.3,
                                                 shadow_terminator_offset=0.2))
    assert compat.shadow_terminator(old) == pytest.approx((0.3, 0.2))
    assert compat.shadow_terminator(SimpleNamespace()) == pytest.approx((0.1, 0.0))
    ob = bpy.data.objects.new("t", None)
    ob.shadow_terminator_geometry_offset, ob.shadow_terminator_shading_offset = 0.4, 0.05
    assert compat.shadow_terminator(ob) == pytest.approx((0.4, 0.05))
