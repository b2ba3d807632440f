"""Render passes: which ones the engine writes, and writing them into
Blender's render result (rows bottom-up, float32, flattened). Pass names
are Blender's own for the running version (pass_name)."""
import bpy
import numpy as np
from mdlc_core.passes import light_pass_images

#: Blender 5.0 renamed these passes (Cycles writes the new names from 5.0).
RENAMED_IN_5 = {"DiffCol": "Diffuse Color", "Emit": "Emission", "Env": "Environment",
                "DiffDir": "Diffuse Direct", "DiffInd": "Diffuse Indirect",
                "GlossDir": "Glossy Direct", "GlossInd": "Glossy Indirect",
                "GlossCol": "Glossy Color", "TransDir": "Transmission Direct",
                "TransInd": "Transmission Indirect", "TransCol": "Transmission Color",
                "VolumeDir": "Volume Direct", "VolumeInd": "Volume Indirect"}


def pass_name(name: str) -> str:
    """The name of a PASSES pass in the running Blender."""
    return RENAMED_IN_5.get(name, name) if bpy.app.version >= (5, 0, 0) else name


# (Blender pass name before 5.0, channels, channel ids, type, view-layer flag,
# output field: a RenderOutput field or a mdlc_core.passes.LIGHT_PASSES name)
LIGHT_PASSES = (
    ("DiffDir", 3, "RGB", "COLOR", "use_pass_diffuse_direct", "diffuse_direct"),
    ("DiffInd", 3, "RGB", "COLOR", "use_pass_diffuse_indirect", "diffuse_indirect"),
    ("GlossDir", 3, "RGB", "COLOR", "use_pass_glossy_direct", "glossy_direct"),
    ("GlossInd", 3, "RGB", "COLOR", "use_pass_glossy_indirect", "glossy_indirect"),
    ("GlossCol", 3, "RGB", "COLOR", "use_pass_glossy_color", "glossy_color"),
    ("TransDir", 3, "RGB", "COLOR", "use_pass_transmission_direct", "transmission_direct"),
    ("TransInd", 3, "RGB", "COLOR", "use_pass_transmission_indirect", "transmission_indirect"),
    ("TransCol", 3, "RGB", "COLOR", "use_pass_transmission_color", "transmission_color"),
    ("VolumeDir", 3, "RGB", "COLOR", "cycles.use_pass_volume_direct", "volume_direct"),
    ("VolumeInd", 3, "RGB", "COLOR", "cycles.use_pass_volume_indirect", "volume_indirect"),
)
PASSES = (
    ("Combined", 4, "RGBA", "COLOR", None, "combined"),
    ("Depth", 1, "Z", "VALUE", "use_pass_z", "depth"),
    ("Normal", 3, "XYZ", "VECTOR", "use_pass_normal", "normal"),
    ("DiffCol", 3, "RGB", "COLOR", "use_pass_diffuse_color", "diffuse_color"),
    *LIGHT_PASSES,
    ("Emit", 3, "RGB", "COLOR", "use_pass_emit", "emission"),
    ("Env", 3, "RGB", "COLOR", "use_pass_environment", "environment"),
    ("Gather Points", 1, "X", "VALUE", "mdlc.use_pass_gather_points", "gather_points"),
    ("Cut Size", 1, "X", "VALUE", "mdlc.use_pass_cut_size", "cut_size"),
    ("Shadow Rays", 1, "X", "VALUE", "mdlc.use_pass_shadow_rays", "shadow_rays"),
    ("Error Bound", 1, "X", "VALUE", "mdlc.use_pass_error_bound", "error_bound"),
)


def _enabled(view_layer, flag) -> bool:
    """Blender's own flags live on the view layer, MDLC's on view_layer.mdlc,
    the volume passes' on view_layer.cycles (False without Cycles)."""
    if flag is None:
        return True
    owner, _, name = flag.rpartition(".")
    holder = getattr(view_layer, owner, None) if owner else view_layer
    return bool(getattr(holder, name, False))


NOISY = "Noisy Image"  # Combined before denoising, as Cycles names it


def wants_light_passes(view_layer) -> bool:
    """Whether the view layer asks for a diffuse, glossy, transmission or
    volume light or colour pass (the core then splits its sums:
    RenderSettings.light_passes)."""
    return any(_enabled(view_layer, flag) for *_, flag, _ in LIGHT_PASSES)


def register_passes(engine, scene, view_layer):
    for name, channels, ids, kind, flag, _ in PASSES:
        if _enabled(view_layer, flag):
            engine.register_pass(scene, view_layer, pass_name(name), channels, ids, kind)
    if scene.mdlc.use_denoising:
        engine.register_pass(scene, view_layer, NOISY, 4, "RGBA", "COLOR")
    for group in view_layer.lightgroups:
        engine.register_pass(scene, view_layer, light_group_pass(group.name), 3, "RGB", "COLOR")


def light_group_pass(name: str) -> str:
    """The pass of a light group, named as Cycles names it."""
    return f"Combined_{name}"


def light_group_passes(output, names) -> dict:
    """{pass name: (H, W, 3)} of the RenderOutput's light groups, which are
    in the order of `names` (the view layer's light groups)."""
    if output.light_groups is None:
        return {}
    return {light_group_pass(name): output.light_groups[:, :, k]
            for k, name in enumerate(names)}


def nonfinite_warning(stats) -> str | None:
    """The message naming the passes in which the core produced NaN or Inf
    (RenderStats.nonfinite), None when it produced none."""
    if not stats.nonfinite:
        return None
    names = {field: pass_name(name) for name, *_, field in PASSES}
    found = ", ".join(f"{names.get(f, f)} ({n:,} values)" for f, n in stats.nonfinite.items())
    return (f"MDLC produced NaN or Inf in the {found} pass; they are written as 0. "
            "This is a bug in MDLC: please report it with the scene")


def _images(output) -> dict:
    """{output field: image} of a RenderOutput: its fields and, when it was
    rendered with light passes, those divided by their colours as Cycles
    stores them (mdlc_core.passes.light_pass_images)."""
    images = {field: getattr(output, field, None) for *_, field in PASSES}
    if output.light_passes is not None:
        images.update(light_pass_images(output))
    return images


def write_passes(result, output, extra=None):
    """Copy every pass present in the result's first layer from the core's
    RenderOutput, and those of `extra` ({pass name: (H, W, C) array}).
    Blender gets finite values only: NaN and Inf become 0 here, after the
    core has counted them (RenderStats.nonfinite, reported by the engine
    with nonfinite_warning)."""
    layer = result.layers[0]
    images = _images(output)
    arrays = [(pass_name(name), channels, images[field])
              for name, channels, _, _, _, field in PASSES if images[field] is not None]
    arrays += [(name, a.shape[-1], a) for name, a in (extra or {}).items()]
    for name, channels, array in arrays:
        p = layer.passes.find_by_name(name, "") if hasattr(layer.passes, "find_by_name") else None
        if p is None:
            p = next((q for q in layer.passes if q.name == name), None)
        if p is None:
            continue
        data = np.ascontiguousarray(array, np.float32).reshape(-1)
        if data.size != len(p.rect) * channels:
            raise RuntimeError(f"pass {name}: {data.size} values for {len(p.rect)} pixels")
        p.rect.foreach_set(np.nan_to_num(data, nan=0.0, posinf=0.0, neginf=0.0))
