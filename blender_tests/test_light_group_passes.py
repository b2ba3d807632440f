"""Light groups (View Layer > Light Groups, Object and World > Light
Group): MDLC writes a Combined_<name> pass per group, as Cycles does; the
groups add up to Combined, and each matches Cycles' own pass. The
Emission and Environment passes (what eye rays see of emitters and of the
world) match Cycles' too."""
import bpy
import numpy as np

import harness
from addon.passes import pass_name

RES = (64, 36)


def two_group_scene():
    """The factory cube on a floor: the point light in group 'key', an
    area light in 'fill', the floor glowing faintly in 'key', the world
    dim in 'fill'."""
    scene = harness.factory_scene(RES)
    harness.diffuse_materials()
    harness.add_floor(0.5, size=6.0)  # the world shows around it
    floor = bpy.context.object
    floor.data.materials[0].node_tree.nodes["Principled BSDF"].inputs[
        "Emission Strength"].default_value = 0.02
    floor.data.materials[0].node_tree.nodes["Principled BSDF"].inputs[
        "Emission Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    bpy.ops.object.light_add(type="AREA", location=(-3.0, -2.0, 3.0))
    area = bpy.context.object
    area.data.energy, area.data.size = 300.0, 1.0
    area.rotation_euler = (0.6, -0.6, 0.0)
    view_layer = bpy.context.view_layer
    for name in ("key", "fill"):
        bpy.ops.scene.view_layer_add_lightgroup(name=name)
    bpy.data.objects["Light"].lightgroup = "key"
    floor.lightgroup = "key"
    area.lightgroup = "fill"
    world = scene.world
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.05, 0.05, 0.05, 1)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
    world.lightgroup = "fill"
    assert [g.name for g in view_layer.lightgroups] == ["key", "fill"]
    view_layer.use_pass_emit = view_layer.use_pass_environment = True
    return scene


def test_group_passes_add_up_and_match_cycles():
    scene = two_group_scene()
    ours = harness.render_mdlc(scene, eye_samples=16, indirect_paths=20000,
                               indirect_bounces=2)
    ref = harness.render_cycles(scene, 1024, bounces=2)
    rgb = ours["Combined"][..., :3]
    total = ours["Combined_key"] + ours["Combined_fill"]
    assert np.abs(total - rgb).max() <= 1e-3 * rgb.mean()
    for name in ("key", "fill"):
        err = harness.relative_error(ours[f"Combined_{name}"], ref[f"Combined_{name}"],
                                     edge_contrast=4.0)  # away from the floor's edges
        energy = ours[f"Combined_{name}"].sum() / ref[f"Combined_{name}"].sum()
        print(f"\nlight group {name}: {100 * err:.2f}% against Cycles 1024 spp away from edges, "
              f"energy {energy:.4f}")
        assert abs(energy - 1) < 0.05
        assert err < 0.10
    for name in (pass_name("Emit"), pass_name("Env")):
        mine, theirs = ours[name], ref[name]
        assert theirs.mean() > 0.001
        err = np.abs(mine - theirs).mean() / theirs.mean()
        print(f"{name}: {100 * err:.2f}% of its mean against Cycles")
        assert err < 0.05
