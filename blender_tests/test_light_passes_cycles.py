"""Diffuse and glossy light passes (View Layer > Passes > Light): MDLC
writes Cycles' Direct, Indirect and Color passes, each light pass divided
by its colour as Cycles stores it, so the compositor's (direct +
indirect) x colour + emission + environment rebuilds Combined; and each
pass matches Cycles' own on a glossy cube and floor beside a mirror, with
two bounces of indirect light."""
import bpy
import numpy as np

import harness
from addon.passes import pass_name

RES = (64, 36)
KINDS = ("Diff", "Gloss", "Trans")
LIGHT = [f"{k}{part}" for k in KINDS for part in ("Dir", "Ind", "Col")]


def mirror_scene():
    """The factory cube and a floor, both Principled (specular 0.5,
    roughness 0.4), a mirror (metallic, roughness 0) standing behind the
    cube, the factory point light and a dim grey world."""
    scene = harness.factory_scene(RES)
    harness.add_floor(0.5, size=12.0)
    for mat in bpy.data.materials:
        bsdf = mat.node_tree.nodes.get("Principled BSDF") if mat.node_tree else None
        if bsdf is not None:
            bsdf.inputs["Specular IOR Level"].default_value = 0.5
            bsdf.inputs["Roughness"].default_value = 0.4
    bpy.ops.mesh.primitive_plane_add(size=3.0, location=(-2.5, 2.5, 0.5),
                                     rotation=(1.5708, 0.0, 0.7854))
    bpy.context.object.data.materials.append(harness.principled_material(
        "Mirror", {"Base Color": (0.9, 0.9, 0.9, 1.0), "Metallic": 1.0, "Roughness": 0.0}))
    world = scene.world
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.05, 0.05, 0.05, 1)
    view_layer = bpy.context.view_layer
    for flag in ("diffuse_direct", "diffuse_indirect", "diffuse_color", "glossy_direct",
                 "glossy_indirect", "glossy_color", "transmission_direct",
                 "transmission_indirect", "transmission_color", "emit", "environment"):
        setattr(view_layer, f"use_pass_{flag}", True)
    return scene


def test_light_passes_rebuild_combined_and_match_cycles():
    scene = mirror_scene()
    ours = harness.render_mdlc(scene, eye_samples=16, indirect_paths=20000,
                               indirect_bounces=2)
    ref = harness.render_cycles(scene, 1024, bounces=2, specular=1)
    names = {n: pass_name(n) for n in LIGHT + ["Emit", "Env"]}
    for n in names.values():
        assert n in ours and n in ref, n
    rgb = ours["Combined"][..., :3]
    rebuilt = ours[names["Emit"]] + ours[names["Env"]]
    for k in KINDS:
        light = ours[names[k + "Dir"]] + ours[names[k + "Ind"]]
        rebuilt = rebuilt + light * ours[names[k + "Col"]]
    assert np.abs(rebuilt - rgb).max() <= 2e-3 * rgb.mean()
    assert not ours[names["TransDir"]].any() and not ours[names["TransCol"]].any()
    # The light of each pass (pass x colour), and the colours. Indirect
    # light is darker where VPLs are clamped (the cube's foot) and in the
    # floor's glossy reflection of the cube (a glossy lobe lit by VPLs);
    # MDLC's Glossy Color is its own lobe's albedo (single-scattering GGX,
    # Schlick's Fresnel), darker than Cycles' estimate of its lobe's.
    bounds = {"DiffDir": (0.05, 0.03), "GlossDir": (0.08, 0.05), "DiffInd": (0.30, 0.10),
              "GlossInd": (0.45, 0.20), "DiffCol": (0.03, 0.03), "GlossCol": (0.25, 0.15)}
    measured = {}
    for short in bounds:
        mine, theirs = ours[names[short]], ref[names[short]]
        if not short.endswith("Col"):
            color = names[short[:-3] + "Col"]
            mine, theirs = mine * ours[color], theirs * ref[color]
        measured[short] = (harness.relative_error(mine, theirs, edge_contrast=4.0),
                           mine.sum() / theirs.sum())
        print(f"\n{short}: {100 * measured[short][0]:.2f}% against Cycles 1024 spp "
              f"away from edges, energy {measured[short][1]:.4f}")
    for short, (err, energy) in measured.items():
        assert err < bounds[short][0], short
        assert abs(energy - 1) < bounds[short][1], short
