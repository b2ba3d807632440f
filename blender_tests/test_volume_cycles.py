"""Volumes: Principled Volume, Volume Scatter and Volume Absorption on
meshes and on the World export as media, and MDLC renders a spot light's
shaft in fog as Cycles does (CPU, direct light: single scattering)."""
import bpy
import numpy as np
import pytest

import harness
from addon.export import export_scene
from addon.passes import pass_name

RES = (64, 36)


def volume_material(name, kind="ShaderNodeVolumePrincipled", surface=False, **inputs):
    """A material whose Volume output is a `kind` node with these socket
    values; its Surface output is unlinked unless `surface`."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    out = next(n for n in nodes if n.type == "OUTPUT_MATERIAL")
    if not surface:
        for link in list(out.inputs["Surface"].links):
            mat.node_tree.links.remove(link)
    node = nodes.new(kind)
    for key, value in inputs.items():
        node.inputs[key].default_value = value
    mat.node_tree.links.new(node.outputs[0], out.inputs["Volume"])
    return mat


def volume_warnings(report):
    """The export warnings about volumes (others, such as a newer Blender's
    light node tree, are not what these tests check)."""
    return [w for w in report.warnings
            if any(k in w for k in ("Volume", "volume", "OpenVDB", "Fog", "Ink", "Smoke", "World"))]


def fog_box(mat, size=8.0, location=(0, 0, 1)):
    bpy.ops.mesh.primitive_cube_add(size=size, location=location)
    ob = bpy.context.object
    ob.name = "Fog"
    ob.data.materials.append(mat)
    return ob


def test_volume_shaders_export_as_media(scene):
    """Cycles' coefficients (kernel/svm/closure.h): Principled sigma_s =
    density x colour, sigma_a = density (1 - colour)(1 - sqrt(absorption
    colour)); Volume Absorption sigma_a = density (1 - colour); a volume
    without a surface shader only bounds its medium; a world volume fills
    space."""
    fog_box(volume_material("Fog", Density=0.5, Color=(0.8, 0.6, 0.4, 1),
                            **{"Absorption Color": (0.25, 0.0, 1.0, 1), "Anisotropy": 0.3}))
    ink = volume_material("Ink", "ShaderNodeVolumeAbsorption", surface=True, Density=2.0,
                          Color=(0.5, 1.0, 0.0, 1))
    bpy.data.objects["Cube"].data.materials[0] = ink
    world = scene.world
    world.use_nodes = True
    scatter = world.node_tree.nodes.new("ShaderNodeVolumeScatter")
    scatter.inputs["Density"].default_value = 0.01
    out = next(n for n in world.node_tree.nodes if n.type == "OUTPUT_WORLD")
    world.node_tree.links.new(scatter.outputs[0], out.inputs["Volume"])
    core, _, report = export_scene(bpy.context.evaluated_depsgraph_get())
    by_name = {m.name: m for m in core.materials}
    fog, cube = by_name["Fog"], by_name["Ink"]
    assert fog.volume >= 0 and not fog.surface and cube.volume >= 0 and cube.surface
    medium = core.media[fog.volume]
    color = np.array([0.8, 0.6, 0.4])
    assert np.allclose(medium.scattering, 0.5 * color)
    assert np.allclose(medium.absorption, 0.5 * (1 - color) * (1 - np.sqrt([0.25, 0.0, 1.0])))
    assert medium.anisotropy == pytest.approx(0.3)
    assert np.allclose(core.media[cube.volume].absorption, 2.0 * np.array([0.5, 0.0, 1.0]))
    assert not core.media[cube.volume].scattering.any()
    assert core.world_medium >= 0
    assert np.allclose(core.media[core.world_medium].scattering, 0.01 * 0.8)
    assert not volume_warnings(report), report.warnings


def test_open_volume_mesh_is_warned_about(scene):
    from addon.engine import last_render
    bpy.ops.mesh.primitive_plane_add(size=4.0, location=(0, 0, 1.5))
    bpy.context.object.name = "Sheet"
    bpy.context.object.data.materials.append(volume_material("Fog", Density=0.2))
    out = harness.render_mdlc(scene, eye_samples=1)
    assert np.isfinite(out["Combined"]).all()
    said = " ".join(last_render["warnings"])
    assert "Sheet hold a volume but their meshes are not closed" in said


def shaft_scene(world_fog: bool, anisotropy=0.0, area_lights=0):
    """The factory cube on a floor, lit by a narrow spot light from above
    through fog (a box of Principled Volume around them, or the World's
    volume), seen by the factory camera; with `area_lights` small area
    lights in a ring inside the fog too (64 light points each: MDLC cuts
    through them)."""
    scene = harness.factory_scene(RES)
    harness.diffuse_materials()
    harness.add_floor(0.5, size=12.0)
    light = bpy.data.objects["Light"]
    light.data.type = "SPOT"
    light.data.energy = 3000.0
    light.data.spot_size = 0.5
    light.data.spot_blend = 0.2
    light.location = (2.0, 1.0, 4.5)
    light.rotation_euler = (0.25, 0.3, 0.0)
    fog = dict(Density=0.15, Color=(0.9, 0.9, 0.9, 1), Anisotropy=anisotropy)
    if world_fog:
        world = scene.world
        world.use_nodes = True
        node = world.node_tree.nodes.new("ShaderNodeVolumePrincipled")
        for key, value in fog.items():
            node.inputs[key].default_value = value
        out = next(n for n in world.node_tree.nodes if n.type == "OUTPUT_WORLD")
        world.node_tree.links.new(node.outputs[0], out.inputs["Volume"])
    else:
        fog_box(volume_material("Fog", **fog), size=9.0, location=(0, 0, 2.5))
    for k in range(area_lights):
        angle = 2 * np.pi * k / area_lights
        data = bpy.data.lights.new(f"Area{k}", "AREA")
        data.energy, data.size = 60.0, 0.3
        data.color = (1.0, 0.6 + 0.4 * (k % 2), 0.5 + 0.5 * (k % 3 == 0))
        ob = bpy.data.objects.new(f"Area{k}", data)
        ob.location = (3.0 * np.cos(angle), 3.0 * np.sin(angle), 2.5)
        ob.rotation_euler = (0.6 * np.sin(angle), -0.6 * np.cos(angle), 0.0)
        scene.collection.objects.link(ob)
    return scene


@pytest.mark.parametrize("world_fog, anisotropy, area_lights",
                         [(False, 0.0, 0), (True, 0.0, 0), (False, 0.6, 0), (False, 0.0, 10)])
def test_light_shaft_in_fog_matches_cycles(world_fog, anisotropy, area_lights):
    """A spot light's shaft in fog against Cycles at 1024 samples (and 10
    area lights in the fog: 640 light points, cut by MDLC): mean relative
    error away from edges within 5%, energy within 2%; the Volume Direct
    pass holds the fog's light."""
    scene = shaft_scene(world_fog, anisotropy, area_lights)
    bpy.context.view_layer.cycles.use_pass_volume_direct = True
    # With many lights a pixel's cut grows with its gather points: fewer eye
    # samples keep the test quick.
    ours = harness.render_mdlc(scene, eye_samples=32 if area_lights else 64, volume_samples=16)
    ref = harness.render_cycles(scene, 1024)
    a, b = ours["Combined"], ref["Combined"]
    err = harness.relative_error(a, b, edge_contrast=4.0)
    ratio = a[..., :3].sum() / b[..., :3].sum()
    vol = pass_name("VolumeDir")
    share = ours[vol].sum() / a[..., :3].sum()
    ref_share = ref[vol].sum() / b[..., :3].sum()
    print(f"\nfog world={world_fog} g={anisotropy} area lights {area_lights}: error {100 * err:.2f}%, energy {ratio:.4f}, "
          f"volume share {share:.3f} (Cycles {ref_share:.3f})")
    assert err < 0.05
    assert abs(ratio - 1) < 0.02
    assert abs(share / ref_share - 1) < 0.05


@pytest.mark.parametrize("kelvin", [1500.0, 5000.0])
def test_blackbody_volume_matches_cycles(kelvin):
    """A box of absorbing gas glowing by Principled Volume blackbody
    emission (intensity 1, a tint) in place of the cube, lifted off the
    floor it lights (a face on the floor would make a coplanar tie), the
    factory light off: against Cycles at 512 samples, the colour (energy
    per channel; at 1500 K blue is 0 in both) within 3%, the channels'
    ratios to each other within 0.3% (the hue: the same paths carry all
    three), and the mean relative error away from edges within 8%."""
    scene = harness.factory_scene(RES)
    harness.diffuse_materials()
    harness.add_floor(0.5, size=12.0)
    bpy.data.objects["Light"].hide_render = True
    gas = volume_material("Gas", Density=0.5, Color=(0.0, 0.0, 0.0, 1),
                          **{"Blackbody Intensity": 1.0, "Temperature": kelvin,
                             "Blackbody Tint": (1.0, 0.8, 0.6, 1.0)})
    bpy.data.objects["Cube"].data.materials[0] = gas
    bpy.data.objects["Cube"].location.z = 0.25
    core, _, report = export_scene(bpy.context.evaluated_depsgraph_get())
    assert not volume_warnings(report), report.warnings
    ours = harness.render_mdlc(scene, eye_samples=16)["Combined"]
    ref = harness.render_cycles(scene, 512)["Combined"]
    err = harness.relative_error(ours, ref, edge_contrast=4.0)
    ours_rgb, ref_rgb = ours[..., :3].sum(axis=(0, 1)), ref[..., :3].sum(axis=(0, 1))
    lit = ref_rgb > 1e-6 * ref_rgb.max()
    colour = ours_rgb[lit] / ref_rgb[lit]
    print(f"\nblackbody {kelvin:.0f} K: error {100 * err:.2f}%, energy per lit channel "
          f"{np.round(colour, 4)}")
    assert np.all(np.abs(colour - 1) < 0.03)
    assert np.ptp(colour) < 0.003 * colour.mean()
    assert np.all(ours_rgb[~lit] <= 1e-6 * ours_rgb.max())
    assert err < 0.08


def write_smoke_vdb(path, n=24, seed=0, temperature=False):
    """A smoke-like float grid 'density' (Gaussian puffs, peak 1) of n^3
    voxels of 1/n m, written with Blender's OpenVDB module (and with
    `temperature` a grid 'temperature' of the same values)."""
    from addon.export.volume_object import _openvdb
    vdb = _openvdb()
    rng = np.random.default_rng(seed)
    x = (np.arange(n) + 0.5) / n
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    d = np.zeros((n, n, n))
    for _ in range(5):
        c, r = rng.uniform(0.3, 0.7, 3), rng.uniform(0.1, 0.2)
        d += np.exp(-((X - c[0]) ** 2 + (Y - c[1]) ** 2 + (Z - c[2]) ** 2) / (2 * r * r))
    grid = vdb.FloatGrid()
    grid.copyFromArray((d / d.max()).astype(np.float32))
    grid.name = "density"
    grid.transform = vdb.createLinearTransform(voxelSize=1.0 / n)
    grids = [grid]
    if temperature:
        hot = grid.deepCopy()
        hot.name = "temperature"
        grids.append(hot)
    vdb.write(path, grids=grids)


def smoke_scene(path):
    """A smoke grid (a Volume object reading `path`, 2 m across, Principled
    Volume density 6) on the floor under the factory light made a spot, in
    place of the cube."""
    scene = harness.factory_scene(RES)
    harness.diffuse_materials()
    harness.add_floor(0.5, size=12.0)
    bpy.data.objects.remove(bpy.data.objects["Cube"])
    volume = bpy.data.volumes.new("Smoke")
    volume.filepath = path
    ob = bpy.data.objects.new("Smoke", volume)
    scene.collection.objects.link(ob)
    ob.location = (-1.0, -1.0, -1.0)
    ob.scale = (2.0, 2.0, 2.0)
    mat = volume_material("SmokeMaterial", Density=6.0, Color=(0.8, 0.8, 0.8, 1))
    volume.materials.append(mat)
    light = bpy.data.objects["Light"]
    light.data.type = "SPOT"
    light.data.energy = 3000.0
    light.data.spot_size = 1.2
    light.location = (2.0, 1.0, 4.5)
    light.rotation_euler = (0.25, 0.3, 0.0)
    return scene


def test_smoke_grid_matches_cycles(tmp_path):
    """A heterogeneous OpenVDB grid lit by a spot light against Cycles at
    1024 samples (MDLC walks nearest voxels, Cycles interpolates them):
    mean relative error away from edges within 8%, energy within 3%."""
    path = str(tmp_path / "smoke.vdb")
    write_smoke_vdb(path)
    scene = smoke_scene(path)
    core, _, report = export_scene(bpy.context.evaluated_depsgraph_get())
    grid = next(m for m in core.media if m.density is not None)
    assert grid.density.values.shape == (24, 24, 24)
    assert not volume_warnings(report), report.warnings
    ours = harness.render_mdlc(scene, eye_samples=64, volume_samples=16)["Combined"]
    ref = harness.render_cycles(scene, 1024)["Combined"]
    err = harness.relative_error(ours, ref, edge_contrast=4.0)
    ratio = ours[..., :3].sum() / ref[..., :3].sum()
    print(f"\nsmoke grid: error {100 * err:.2f}%, energy {ratio:.4f}")
    assert err < 0.08
    assert abs(ratio - 1) < 0.03


@pytest.mark.xfail(bpy.app.version >= (5, 1, 0), strict=True,
                   reason="Cycles 5.1+ emits over a hull padded past the voxels (bpy 5.3.1: "
                          "MDLC 0.885x its energy)")
@pytest.mark.parametrize("space", ["WORLD", "OBJECT"])
def test_glowing_grid_matches_cycles(tmp_path, space):
    """A Volume object's emission does not scale with its density (and in
    Render > Space: Object, emission per metre shrinks with the object's
    scale as density does): a grid of uniform density 0.5 glowing by
    Emission Strength 2, thin (Principled Density 0.02), seen alone (the
    floor and the factory light off: Cycles finds volume emission by
    chance only, its floor is noisy), against Cycles at 512 samples:
    energy within 5%, error away from edges within 8%."""
    from addon.export.volume_object import _openvdb
    vdb = _openvdb()
    grid = vdb.FloatGrid()
    grid.copyFromArray(np.full((24, 24, 24), 0.5, np.float32))
    grid.name = "density"
    grid.transform = vdb.createLinearTransform(voxelSize=1.0 / 24)
    path = str(tmp_path / "glow.vdb")
    vdb.write(path, grids=[grid])
    scene = smoke_scene(path)
    bpy.data.objects["Light"].hide_render = True
    bpy.data.volumes["Smoke"].render.space = space
    for ob in scene.objects:
        ob.hide_render = ob.type == "MESH"
    node = next(n for n in bpy.data.materials["SmokeMaterial"].node_tree.nodes
                if n.type == "PRINCIPLED_VOLUME")
    node.inputs["Density"].default_value = 0.02
    node.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    node.inputs["Emission Strength"].default_value = 2.0
    ours = harness.render_mdlc(scene, eye_samples=16)["Combined"]
    ref = harness.render_cycles(scene, 512)["Combined"]
    err = harness.relative_error(ours, ref, edge_contrast=4.0)
    ratio = ours[..., :3].sum() / ref[..., :3].sum()
    print(f"\nglowing grid, {space} space: error {100 * err:.2f}%, energy {ratio:.4f}")
    assert abs(ratio - 1) < 0.05
    assert err < 0.08


def test_temperature_grid_is_warned_about(tmp_path):
    """Cycles scales the blackbody temperature by a Volume object's
    temperature grid, MDLC does not: a warning says so, and the smoke still
    glows (finite, brighter than without blackbody)."""
    from addon.engine import last_render
    path = str(tmp_path / "fire.vdb")
    write_smoke_vdb(path, temperature=True)
    scene = smoke_scene(path)
    bpy.data.objects["Light"].hide_render = True
    node = next(n for n in bpy.data.materials["SmokeMaterial"].node_tree.nodes
                if n.type == "PRINCIPLED_VOLUME")
    node.inputs["Blackbody Intensity"].default_value = 1.0
    out = harness.render_mdlc(scene, eye_samples=1)["Combined"]
    said = " ".join(last_render["warnings"])
    assert "scales the blackbody temperature by its 'temperature' grid" in said
    assert np.isfinite(out).all() and out[..., :3].max() > 0


def test_missing_vdb_is_warned_about(tmp_path):
    """A Volume object whose file is gone: a warning names it, the rest of
    the scene renders (finite, not black)."""
    from addon.engine import last_render
    scene = smoke_scene(str(tmp_path / "gone.vdb"))
    out = harness.render_mdlc(scene, eye_samples=1)
    assert np.isfinite(out["Combined"]).all() and out["Combined"][..., :3].max() > 0
    said = " ".join(last_render["warnings"])
    assert "Volume 'Smoke': its OpenVDB file" in said and "is missing" in said


def test_fluid_domain_grid_maps_onto_its_box():
    """A gas domain's density (flat, x fastest) becomes a grid over the
    domain's box: voxel (i, j, k) centred at lo + (i + 1/2) size, placed
    by the object's matrix; an empty or unsimulated domain gives none."""
    from addon.export.volume_object import domain_grid
    res = (4, 3, 2)
    flat = np.arange(np.prod(res), dtype=np.float32) + 1.0  # x fastest
    matrix = np.eye(4)
    matrix[:3, 3] = (10.0, 0.0, 0.0)
    grid = domain_grid(flat, res, (-1, -1, -1), (1, 1, 1), matrix)
    assert grid.values.shape == res
    assert grid.values[1, 2, 1] == flat[1 + 2 * 4 + 1 * 12]
    centre = np.array([10.0 - 1 + 1.5 * 0.5, -1 + 2.5 * (2 / 3), -1 + 1.5 * 1.0, 1.0])
    assert np.allclose(grid.world_to_index @ centre, [1, 2, 1, 1])
    assert domain_grid(np.zeros(24), res, (-1, -1, -1), (1, 1, 1), matrix) is None
    assert domain_grid([], (0, 0, 0), (-1, -1, -1), (1, 1, 1), matrix) is None

