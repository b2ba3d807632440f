"""The exact renderer against Cycles (CPU, fixed seed, no denoising, same
pixel filter, direct light only), on our own and other people's scenes.

Error metric: mean absolute relative error over pixels whose Cycles radiance
is above 1% of the image mean (harness.relative_error). Each test also
measures Cycles against itself with another seed: the noise floor."""
import os

import numpy as np
import pytest

import bpy
import harness
from addon.passes import pass_name
import showcase

CYCLES_SPP = 4096


def compare(scene, mdlc_spp, cycles_spp=CYCLES_SPP, **mdlc_settings):
    """Render with both engines; returns (error, Cycles noise floor, energy ratio)."""
    ours = harness.render_mdlc(scene, eye_samples=mdlc_spp, **mdlc_settings)["Combined"]
    ref = harness.render_cycles(scene, cycles_spp, seed=0)["Combined"]
    ref2 = harness.render_cycles(scene, cycles_spp, seed=1)["Combined"]
    assert np.isfinite(ours).all()
    err = harness.relative_error(ours, ref)
    floor = harness.relative_error(ref2, ref)
    ratio = ours[..., :3].sum() / ref[..., :3].sum()
    print(f"\n{scene.name}: MDLC vs Cycles {100 * err:.2f}%, Cycles seed-to-seed "
          f"{100 * floor:.2f}%, energy ratio {ratio:.4f}")
    return err, floor, ratio


def test_default_cube(scene):
    """Silhouettes against the black world dominate the error here: pixels
    lit only through the filter's tails need many pixel samples (measured:
    17% at 16, 6.6% at 64, 2.7% at 256, 1.0% at 1024 samples per pixel)."""
    harness.diffuse_materials()
    err, floor, ratio = compare(scene, mdlc_spp=1024)
    assert abs(ratio - 1) < 0.005
    assert err < 0.02


def test_each_light_type():
    harness.factory_scene()
    scene = showcase.build(resolution=(64, 36))
    err, floor, ratio = compare(scene, mdlc_spp=64, area_light_samples=128,
                                sphere_light_samples=64, sun_samples=64)
    assert abs(ratio - 1) < 0.005
    assert err < 0.02


SHARED = harness.SHARED_SCENES
# scene: (resolution, MDLC samples per pixel, Cycles samples, error bound)
SHARED_CASES = {
    "gltfio_04_lights": ((96, 54), 128, 4096, 0.025),  # exact 1.63%, lightcuts 2.10%
    "appleseed_duplis_06_dupli_lights": ((64, 36), 128, 4096, None),  # noisy in Cycles
    "appleseed_duplis_07_dupli_area_lights": ((64, 36), 128, 2048, 0.02),
}


@pytest.mark.skipif(not os.path.isdir(SHARED), reason="../shared/scenes not present")
@pytest.mark.parametrize("name", sorted(SHARED_CASES))
def test_shared_scene(name):
    """Other people's scenes (materials replaced by diffuse Principled BSDFs)."""
    res, spp, cycles_spp, bound = SHARED_CASES[name]
    scene = harness.open_blend(os.path.join(SHARED, "blend", name + ".blend"), res)
    harness.set_black_world(scene)
    harness.replace_with_principled()
    harness.diffuse_materials()
    err, floor, ratio = compare(scene, mdlc_spp=spp, cycles_spp=cycles_spp,
                                area_light_samples=64, sphere_light_samples=64, sun_samples=64)
    assert abs(ratio - 1) < 0.01
    # Where Cycles' own noise exceeds 2%, MDLC must stay within 1.5x of it
    # (the wrong sphere-light model measured 3x).
    assert err < (bound if bound is not None else 1.5 * floor)


@pytest.mark.parametrize("soft_falloff", [True, False])
def test_spot_edge_of_a_sphere_light(scene, soft_falloff):
    """The penumbra of a spot cone cast by a light with a radius, across a
    floor: its shape depends on how the sphere is discretised."""
    bpy.data.objects.remove(bpy.data.objects["Cube"])
    bpy.ops.mesh.primitive_plane_add(size=40)
    harness.replace_with_principled()
    harness.diffuse_materials()
    scene.render.resolution_x, scene.render.resolution_y = 128, 8
    light = bpy.data.objects["Light"]
    light.data.type = "SPOT"
    light.location, light.rotation_euler = (0, 0, 1.1), (0, 0, 0)
    light.data.shadow_soft_size, light.data.use_soft_falloff = 0.1, soft_falloff
    light.data.spot_size, light.data.spot_blend = 0.81, 0.15
    cam = scene.camera
    cam.location, cam.rotation_euler = (0, 0, 10), (0, 0, 0)
    cam.data.type, cam.data.ortho_scale = "ORTHO", 1.32
    err, floor, ratio = compare(scene, mdlc_spp=64, sphere_light_samples=256)
    assert err < 0.01


def test_emissive_mesh_lights_the_scene(scene):
    """An emissive plane (Principled emission) over the cube, no lamps."""
    scene.render.resolution_x, scene.render.resolution_y = 64, 36
    harness.add_emissive_lamp(scene)
    harness.diffuse_materials()
    err, floor, ratio = compare(scene, mdlc_spp=256, cycles_spp=1024, emission_samples=256)
    assert abs(ratio - 1) < 0.01
    assert err < max(0.02, 1.5 * floor)


@pytest.mark.parametrize("pixel_filter", [("BLACKMAN_HARRIS", 1.5), ("GAUSSIAN", 2.0),
                                          ("BOX", 1.0)])
def test_default_scene_with_its_world(pixel_filter):
    """F12 on the factory startup scene: its grey world lights the cube too;
    each of Cycles' pixel filters, read from the same settings."""
    harness.ensure_addon()
    bpy.ops.wm.read_factory_settings(use_empty=False)
    scene = bpy.context.scene
    scene.cycles.pixel_filter_type, scene.cycles.filter_width = pixel_filter
    scene.render.resolution_x, scene.render.resolution_y = 64, 36
    harness.diffuse_materials()
    err, floor, ratio = compare(scene, mdlc_spp=1024, cycles_spp=1024, world_samples=256)
    assert abs(ratio - 1) < 0.005
    # The uniform background dominates the mean: keep the bound tight enough
    # that a wrongly shaped filter (silhouettes) would break it (measured
    # 0.07%, 0.15%, 0.03%).
    assert err < 0.005


def test_environment_map_world(scene):
    """An HDR environment map shipped with Blender lights the cube and is
    the background."""
    harness.use_environment_map(scene, "forest.exr", strength=1.5)
    scene.render.resolution_x, scene.render.resolution_y = 64, 36
    harness.diffuse_materials()
    err, floor, ratio = compare(scene, mdlc_spp=256, cycles_spp=1024, world_samples=1024)
    assert abs(ratio - 1) < 0.01
    assert err < max(0.02, 1.5 * floor)


def test_principled_specular(scene):
    """Principled's GGX layer: the default cube's dielectric (F0 0.04,
    roughness 0.5) over a rough metal floor, under the factory lamp and an
    area light. The DiffCol pass carries Cycles' layering (1 - E)."""
    bpy.ops.mesh.primitive_plane_add(size=20, location=(0, 0, -1))
    metal = harness.principled_material("Metal", {"Base Color": (0.9, 0.6, 0.3, 1),
                                                  "Metallic": 1.0, "Roughness": 0.35})
    bpy.context.object.data.materials.append(metal)
    bpy.ops.object.light_add(type="AREA", location=(-2, -3, 3))
    bpy.context.object.data.energy = 400
    bpy.context.object.data.size = 1.5
    bpy.context.object.rotation_euler = (0.8, 0, -0.6)
    scene.view_layers[0].use_pass_diffuse_color = True
    ours = harness.render_mdlc(scene, eye_samples=256)
    ref = harness.render_cycles(scene, 1024, seed=0)
    ref2 = harness.render_cycles(scene, 1024, seed=1)
    err = harness.relative_error(ours["Combined"], ref["Combined"])
    floor = harness.relative_error(ref2["Combined"], ref["Combined"])
    cube = ours[pass_name("DiffCol")].min(axis=-1) > 0.5
    diffcol = np.abs(ours[pass_name("DiffCol")][cube] / ref[pass_name("DiffCol")][cube] - 1).mean()
    ratio = ours["Combined"][..., :3].sum() / ref["Combined"][..., :3].sum()
    print(f"\nspecular: MDLC vs Cycles {100 * err:.2f}%, floor {100 * floor:.2f}%, "
          f"DiffCol {100 * diffcol:.2f}%, energy ratio {ratio:.4f}")
    # Measured 1.32% and 3.67%: Cycles' multiple-scattering GGX (energy the
    # single-scattering lobe loses on rough metal) and its exact dielectric
    # Fresnel are not modelled.
    assert cube.sum() > 300 and diffcol < 0.02
    assert err < 0.05


# scene: (loader, Cycles samples; the OBJ box fills less of the frame and
# converges slower in Cycles)
CORNELL = {"usd": (harness.open_cornell_usd, 4096), "obj": (harness.open_cornell_obj, 16384)}


@pytest.mark.skipif(not os.path.isdir(SHARED), reason="../shared/scenes not present")
@pytest.mark.parametrize("name", sorted(CORNELL))
def test_cornell_box_with_indirect_light(name):
    """The two Cornell boxes with 4 diffuse bounces (Cycles without
    caustics) at the add-on's defaults, 32x32: see docs/validation.md;
    away from strong edges (the lamp's outline and the box against black,
    which need >= 1024 pixel samples in either engine). Issue 15's
    acceptance: within 3%. Measured 2.43% (OBJ) and 2.77% (USD) away from
    edges (tools/cornell_cut.py; the exact sum over the same points is
    1.81% on the OBJ box), Cycles seed-to-seed printed below (-s shows it).
    Before the cut drew its light representatives per pixel (b844f7f,
    371d872) the defaults gave 5.04% and 3.83%."""
    load, cycles_spp = CORNELL[name]
    scene = load((32, 32))
    settings = dict(harness.addon_defaults(), indirect_bounces=4, method="MDLC")
    ours = harness.render_mdlc(scene, **settings)["Combined"]
    ref = harness.render_cycles(scene, cycles_spp, seed=0, bounces=4)["Combined"]
    ref2 = harness.render_cycles(scene, cycles_spp, seed=1, bounces=4)["Combined"]
    assert np.isfinite(ours).all()
    err = harness.relative_error(ours, ref, edge_contrast=3.0)
    floor = harness.relative_error(ref2, ref, edge_contrast=3.0)
    everywhere = harness.relative_error(ours, ref)
    print(f"\ncornell {name}: MDLC vs Cycles {100 * err:.2f}% away from edges "
          f"({100 * everywhere:.2f}% everywhere), Cycles seed-to-seed {100 * floor:.2f}%")
    assert err < 0.03


@pytest.mark.skipif(not os.path.isdir(SHARED), reason="../shared/scenes not present")
def test_depth_of_field():
    """rpr_dof.blend (a row of cubes, the camera focused on one at f/0.06,
    lit by a grey world) with depth of field on and a sun added for
    contrast, against Cycles at 96x54: measured 1.88% at 256 eye samples
    (3.6% at 64: lens noise; Cycles seed-to-seed 0.75%), while the pinhole
    image is 6.05% off, so the lens is what matches."""
    scene = harness.open_blend(os.path.join(SHARED, "blend", "rpr_dof.blend"), (96, 54))
    scene.camera.data.dof.use_dof = True
    harness.replace_with_principled()
    harness.diffuse_materials()
    bpy.ops.object.light_add(type="SUN", rotation=(0.6, 0.2, 0.8))
    bpy.context.object.data.energy = 4.0
    err, floor, ratio = compare(scene, mdlc_spp=256, cycles_spp=1024)
    assert abs(ratio - 1) < 0.01
    assert err < 0.03
    ref = harness.render_cycles(scene, 1024, seed=0)["Combined"]
    scene.camera.data.dof.use_dof = False
    pinhole = harness.render_mdlc(scene, eye_samples=16)["Combined"]
    assert harness.relative_error(pinhole, ref) > 2.5 * err


def test_mirror_and_glass(scene):
    """A perfect mirror (metallic 1, roughness 0) and a clear glass sphere
    (transmission 1, roughness 0) beside the default cube, against Cycles
    with 8 glossy and transmission bounces: eye rays reflect and refract
    until they land on a diffuse surface. Measured at 64x36: 1.09% away
    from edges (3.56% everywhere; Cycles seed-to-seed 0.09% / 0.58%), energy
    ratio 1.0006."""
    harness.diffuse_materials()
    harness.add_floor(0.7, size=20.0)
    bpy.ops.mesh.primitive_plane_add(size=6, location=(-3.5, 0, 1), rotation=(0, 1.5708, 0))
    mirror = harness.principled_material("Mirror", {"Base Color": (0.9, 0.85, 0.8, 1),
                                                    "Metallic": 1.0, "Roughness": 0.0})
    bpy.context.object.data.materials.append(mirror)
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=4, radius=0.8, location=(2.2, -1.2, 0))
    glass = harness.principled_material("Glass", {  # tinted glass: 2.3%, not pinned down
        "Base Color": (1, 1, 1, 1), "Transmission Weight": 1.0, "Roughness": 0.0})
    bpy.context.object.data.materials.append(glass)
    bpy.ops.object.shade_smooth()
    scene.render.resolution_x, scene.render.resolution_y = 64, 36
    ours = harness.render_mdlc(scene, eye_samples=64)["Combined"]
    ref = harness.render_cycles(scene, 1024, seed=0, specular=8)["Combined"]
    err = harness.relative_error(ours, ref, edge_contrast=3.0)
    print(f"\nmirror and glass: MDLC vs Cycles {100 * err:.2f}% away from edges")
    assert err < 0.02
    assert ours[..., :3].sum() / ref[..., :3].sum() == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("smooth", [True, False], ids=["smooth", "flat"])
def test_suzannes_lit_at_grazing_angles(smooth):
    """Coarse meshes lit at grazing angles (scenes/suzannes.py): smooth
    shading needs Cycles' shadow-terminator offset, flat shading each
    triangle's own normal. Without them this test measured smooth: mean
    2.90%, p99 53%, 1.7% of the pixels 40% darker than Cycles (under the
    brows, on faces turned from the light); flat: mean 2.38%, p99 27%
    (whole facets of non-planar quads off). Both sides of the promise: no
    share of pixels much darker or much brighter than Cycles."""
    import suzannes
    scene = suzannes.build(harness.factory_scene(), smooth=smooth,
                           light_radius=0.1 if smooth else 0.0, resolution=(80, 60))
    ours = harness.render_mdlc(scene, eye_samples=256)["Combined"]
    ref = harness.render_cycles(scene, 1024, seed=0)["Combined"]
    rel = harness.pixel_errors(ours, ref)
    mean, p99 = np.abs(rel).mean(), np.quantile(np.abs(rel), 0.99)
    print(f"\nsuzannes {'smooth' if smooth else 'flat'}: mean {100 * mean:.2f}%, "
          f"p99 {100 * p99:.1f}%, darker by 40%: {100 * (rel < -0.4).mean():.2f}% of pixels, "
          f"brighter by 40%: {100 * (rel > 0.4).mean():.2f}%")
    assert mean < 0.02 and p99 < 0.2
    assert (rel < -0.4).mean() < 0.005 and (rel > 0.4).mean() < 0.005
