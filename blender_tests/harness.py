"""Helpers for tests that run bpy in-process: factory scenes, renders with
MDLC or Cycles into multilayer EXR files, and image comparisons.

Pass arrays returned here are (H, W, C) float32 with row 0 at the bottom,
like Blender's render result.
"""
from __future__ import annotations

import os
import sys
import tempfile

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED_SCENES = os.path.join(os.path.dirname(REPO), "shared", "scenes")

import bpy  # noqa: E402

_registered = False


def ensure_addon():
    """Register the add-on from this checkout once per process."""
    global _registered
    if not _registered:
        if REPO not in sys.path:
            sys.path.insert(0, REPO)
        import addon
        addon.register()
        _registered = True


def addon_defaults() -> dict:
    """The defaults declared on scene.mdlc's properties (what a new scene
    gets), by property name."""
    ensure_addon()
    props = bpy.types.Scene.bl_rna.properties["mdlc"].fixed_type.properties
    return {p.identifier: p.default for p in props
            if p.identifier != "rna_type" and not getattr(p, "is_array", False)}


def factory_scene(resolution=(96, 54)):
    """Factory startup scene, world black, at a test resolution."""
    ensure_addon()
    bpy.ops.wm.read_factory_settings(use_empty=False)
    scene = bpy.context.scene
    set_black_world(scene)
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    return scene


def open_blend(path, resolution=None):
    ensure_addon()
    bpy.ops.wm.open_mainfile(filepath=path)
    scene = bpy.context.scene
    if resolution is not None:
        scene.render.resolution_x, scene.render.resolution_y = resolution
        scene.render.resolution_percentage = 100
    return scene


def set_black_world(scene):
    world = scene.world or bpy.data.worlds.new("World")
    scene.world = world
    world.color = (0, 0, 0)
    if world.node_tree is not None:
        for n in world.node_tree.nodes:
            if n.type == "BACKGROUND":
                n.inputs["Color"].default_value = (0, 0, 0, 1)
                n.inputs["Strength"].default_value = 0.0


def read_exr(path) -> dict:
    """Passes of a Blender multilayer EXR: {'Combined': (H,W,4), 'Depth': (H,W,1), ...}."""
    import OpenEXR
    out = {}
    with OpenEXR.File(path, separate_channels=True) as f:
        for part in f.parts:
            chans = {}
            for name, ch in part.channels.items():
                bits = name.split(".")
                chans.setdefault(bits[-2], {})[bits[-1]] = ch.pixels
            for pname, comps in chans.items():
                order = [c for c in "RGBAXYZ" if c in comps] or sorted(comps)
                arr = np.stack([comps[c] for c in order], axis=-1).astype(np.float32)
                out[pname] = arr[::-1].copy()  # EXR rows are top-down
    return out


def render_to_passes(scene, check_finite: bool = True) -> dict:
    """Render the scene's current engine to a temporary multilayer EXR and
    read every pass back. For MDLC, first assert that its core produced no
    NaN or Inf (the EXR cannot show them: the add-on writes them as 0),
    unless check_finite is False (tests of that very report)."""
    scene.render.image_settings.media_type = "MULTI_LAYER_IMAGE"
    scene.render.image_settings.color_depth = "32"
    fd, path = tempfile.mkstemp(suffix=".exr")
    os.close(fd)
    scene.render.filepath = path
    scene.render.use_file_extension = False
    try:
        bpy.ops.render.render(write_still=True, scene=scene.name)
        if os.path.getsize(path) == 0:
            raise RuntimeError("the render wrote no image")
        if scene.render.engine == "MDLC" and check_finite:
            assert_core_finite()
        return read_exr(path)
    finally:
        os.remove(path)


def assert_core_finite():
    """The last MDLC render's core output had no NaN or Inf in any pass."""
    from addon import engine
    stats = engine.last_render["stats"]
    assert stats is not None, f"MDLC did not finish: {engine.last_render['error']}"
    assert not stats.nonfinite, f"the core produced NaN or Inf: {stats.nonfinite}"


def render_mdlc(scene, eye_samples=16, **settings) -> dict:
    """Render with MDLC; direct light only (as render_cycles) unless
    indirect_paths is given."""
    scene.render.engine = "MDLC"
    scene.mdlc.eye_samples = eye_samples
    scene.mdlc.indirect_paths = 0
    for k, v in settings.items():
        setattr(scene.mdlc, k, v)
    return render_to_passes(scene)


def render_cycles(scene, samples=256, seed=0, bounces=0, specular=0) -> dict:
    """Cycles on the CPU, fixed seed, no denoising or adaptive sampling, same
    pixel filter as the scene; `bounces` diffuse (and glossy) bounces without
    caustics, what MDLC's VPLs carry (0: direct light only); `specular`
    glossy and transmission bounces more, for eye rays through mirrors and
    glass."""
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = samples
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.seed = seed
    c.max_bounces = bounces + specular
    c.diffuse_bounces = bounces
    c.glossy_bounces = bounces + specular
    c.transmission_bounces = specular
    c.volume_bounces = c.transparent_max_bounces = 0
    c.caustics_reflective = c.caustics_refractive = False
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.use_light_tree = True
    scene.render.threads_mode = "AUTO"
    return render_to_passes(scene)


def relative_error(ours: np.ndarray, ref: np.ndarray, floor: float = 0.01,
                   edge_contrast: float | None = None) -> float:
    """Mean absolute relative error of RGB over pixels whose reference
    radiance (mean of RGB) is above `floor` x the image mean; with
    edge_contrast, only over pixels whose 3x3 neighbourhood in the reference
    spans less than that ratio (brightest / darkest): away from silhouettes
    against black and from the edges of light sources, which need far more
    pixel samples than the rest of the image to converge in either engine."""
    return float(np.mean(np.abs(pixel_errors(ours, ref, floor, edge_contrast))))


def pixel_errors(ours: np.ndarray, ref: np.ndarray, floor: float = 0.01,
                 edge_contrast: float | None = None,
                 region: np.ndarray | None = None) -> np.ndarray:
    """The signed relative errors (ours - ref) / ref of the pixels
    relative_error averages (a flat array); with region (H, W), of those
    inside it only."""
    a = ours[..., :3].astype(np.float64).mean(axis=-1)
    b = ref[..., :3].astype(np.float64).mean(axis=-1)
    mask = b > floor * b.mean()
    if region is not None:
        mask &= region
    if edge_contrast is not None:
        pad = np.pad(b, 1, mode="edge")
        windows = np.lib.stride_tricks.sliding_window_view(pad, (3, 3))
        contrast = windows.max(axis=(-1, -2)) / np.maximum(windows.min(axis=(-1, -2)), 1e-12)
        mask &= contrast < edge_contrast
    if not mask.any():
        raise ValueError("reference image is black")
    return (a[mask] - b[mask]) / b[mask]


def relative_rmse(ours: np.ndarray, ref: np.ndarray) -> float:
    """Root mean square of (ours - ref) over every pixel and RGB channel,
    divided by the reference's mean: noise and blotches weigh by their
    square, dark pixels do not blow up as in a per-pixel ratio."""
    a, b = ours[..., :3].astype(np.float64), ref[..., :3].astype(np.float64)
    if not b.mean() > 0:
        raise ValueError("reference image is black")
    return float(np.sqrt(np.mean((a - b) ** 2)) / b.mean())


def blotch_share(ours: np.ndarray, ref: np.ndarray, ratio: float = 2.0) -> float:
    """Share of pixels whose mean of RGB exceeds `ratio` x the reference's,
    both its own and its average over the pixel's 3x3 neighbourhood (so a
    pixel on the dark side of an edge does not count): the bright spots
    noise and VPL splotches leave."""
    a = ours[..., :3].astype(np.float64).mean(axis=-1)
    b = ref[..., :3].astype(np.float64).mean(axis=-1)
    pad = np.pad(b, 1, mode="edge")
    local = np.lib.stride_tricks.sliding_window_view(pad, (3, 3)).mean(axis=(-1, -2))
    return float(np.mean(a > ratio * np.maximum(local, b)))


def energy_ratio(ours: np.ndarray, ref: np.ndarray) -> float:
    """Total RGB of ours over the reference's."""
    return float(ours[..., :3].astype(np.float64).sum() / ref[..., :3].astype(np.float64).sum())


def diffuse_materials(scene=None, specular=0.0):
    """Make every Principled BSDF purely diffuse (no specular layer), the
    material model MDLC renders."""
    for mat in bpy.data.materials:
        if mat.node_tree is None:
            continue
        for n in mat.node_tree.nodes:
            if n.type == "BSDF_PRINCIPLED":
                n.inputs["Specular IOR Level"].default_value = specular
                n.inputs["Metallic"].default_value = 0.0
                n.inputs["Roughness"].default_value = 1.0
                n.inputs["Coat Weight"].default_value = 0.0
                n.inputs["Sheen Weight"].default_value = 0.0
                n.inputs["Transmission Weight"].default_value = 0.0


def replace_with_principled():
    """Give every material a Principled BSDF of its viewport colour (scenes
    saved for other engines, e.g. appleseed, render black in Cycles) and
    give material-less meshes a default one."""
    for mat in bpy.data.materials:
        mat.use_nodes = True
        nodes = mat.node_tree.nodes
        has = any(n.type == "BSDF_PRINCIPLED" for n in nodes) and any(
            n.type == "OUTPUT_MATERIAL" and n.inputs["Surface"].is_linked for n in nodes)
        if has:
            continue
        nodes.clear()
        out = nodes.new("ShaderNodeOutputMaterial")
        bsdf = nodes.new("ShaderNodeBsdfPrincipled")
        bsdf.inputs["Base Color"].default_value = (*mat.diffuse_color[:3], 1.0)
        mat.node_tree.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    default = None
    for ob in bpy.data.objects:
        if ob.type == "MESH" and not any(s.material for s in ob.material_slots):
            if default is None:
                default = bpy.data.materials.new("DefaultDiffuse")
                default.use_nodes = True
            ob.data.materials.clear()
            ob.data.materials.append(default)


def principled_material(name, inputs: dict):
    """A node material: Principled BSDF with these socket values (by
    socket name, e.g. {"Base Color": (r, g, b, 1), "Metallic": 1.0})."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    for socket, value in inputs.items():
        bsdf.inputs[socket].default_value = value
    return mat


def diffuse_material(name, rgb):
    """A node material: Principled BSDF with this base colour, no specular."""
    return principled_material(name, {"Base Color": (*rgb, 1.0), "Specular IOR Level": 0.0})


def add_floor(grey: float, size: float = 30.0):
    """A diffuse grey floor plane of `size` metres 1 m under the origin (just
    below the factory cube)."""
    bpy.ops.mesh.primitive_plane_add(size=size, location=(0, 0, -1))
    bpy.context.object.data.materials.append(diffuse_material("Floor", (grey, grey, grey)))


def add_emissive_lamp(scene):
    """Replace the factory light by an emissive plane (Principled emission,
    strength 8) above the cube, over a grey floor."""
    bpy.data.objects.remove(bpy.data.objects["Light"])
    add_floor(0.6, size=20.0)
    bpy.ops.mesh.primitive_plane_add(size=1.5, location=(1.5, -1.0, 2.5))
    lamp = diffuse_material("Lamp", (0.0, 0.0, 0.0))
    bsdf = lamp.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Emission Color"].default_value = (1.0, 0.8, 0.6, 1)
    bsdf.inputs["Emission Strength"].default_value = 8.0
    bpy.context.object.data.materials.append(lamp)


def use_environment_map(scene, name="forest.exr", strength=1.0):
    """Light the scene with one of the HDR maps in the bpy wheel only (the
    factory light switched off)."""
    folder = bpy.utils.system_resource("DATAFILES", path="studiolights/world")
    tree = scene.world.node_tree
    env = tree.nodes.new("ShaderNodeTexEnvironment")
    env.image = bpy.data.images.load(os.path.join(folder, name), check_existing=True)
    background = next(n for n in tree.nodes if n.type == "BACKGROUND")
    background.inputs["Strength"].default_value = strength
    tree.links.new(env.outputs["Color"], background.inputs["Color"])
    if "Light" in bpy.data.objects:
        bpy.data.objects["Light"].data.energy = 0.0


def open_cornell_usd(resolution=(64, 64)):
    """The measured Cornell box (../shared/scenes/usd/cornell-box.usda): its
    camera, an emissive quad light; materials made diffuse."""
    ensure_addon()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.usd_import(filepath=os.path.join(SHARED_SCENES, "usd", "cornell-box.usda"))
    scene = bpy.context.scene
    scene.camera = next(o for o in bpy.data.objects if o.type == "CAMERA")
    _cornell_common(scene, resolution)
    return scene


def open_cornell_obj(resolution=(64, 64)):
    """McGuire's CornellBox-Original.obj (no camera: one is placed in front
    of the open side, looking in), its emissive light `Ke 17 12 4`."""
    ensure_addon()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.obj_import(filepath=os.path.join(SHARED_SCENES, "obj", "cornellbox",
                                                "CornellBox-Original.obj"))
    scene = bpy.context.scene
    meshes = [o for o in bpy.data.objects if o.type == "MESH"]
    corners = np.array([o.matrix_world @ v.co for o in meshes for v in o.data.vertices])
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    centre = 0.5 * (lo + hi)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.data.lens = 35.0
    # Blender's OBJ import turns the file's +Y up into +Z; the box opens towards -Y.
    cam.location = (centre[0], lo[1] - 1.45 * (hi[2] - lo[2]), centre[2])
    cam.rotation_euler = (np.pi / 2, 0.0, 0.0)
    scene.camera = cam
    _cornell_common(scene, resolution)
    return scene


def _cornell_common(scene, resolution):
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    set_black_world(scene)
    diffuse_materials()


def region_error(ours: np.ndarray, ref: np.ndarray, region: np.ndarray,
                 floor: float = 0.01) -> float:
    """relative_error over the pixels of `region` (H, W) only."""
    return float(np.mean(np.abs(pixel_errors(ours, ref, floor, region=region))))
