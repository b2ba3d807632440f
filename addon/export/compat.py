"""Blender properties that not every supported version has (4.2 LTS to 5.x),
read with the value Cycles uses where a version lacks them. The exporter
reads version-dependent properties only through here."""


def light_temperature_color(light):
    """The blackbody tint (RGB) when the light uses a colour temperature,
    else None (Blender 4.3 and older have no temperature: white)."""
    if getattr(light, "use_temperature", False):
        return light.temperature_color[:3]
    return None


def light_exposure(light) -> float:
    """Exposure in stops (none before Blender 4.4: 0)."""
    return float(getattr(light, "exposure", 0.0))


def light_normalize(light) -> bool:
    """Whether power is independent of the light's size (no such option
    before Blender 4.4, where it always was: True)."""
    return bool(getattr(light, "normalize", True))


def light_soft_falloff(light) -> bool:
    """Point and spot lights' soft falloff (Cycles' default: True)."""
    return bool(getattr(light, "use_soft_falloff", True))


def shadow_terminator(ob) -> tuple[float, float]:
    """Object > Shading > Shadow Terminator: (geometry offset, shading
    offset). On the object in Blender 5.0; in its Cycles settings
    (`cycles.shadow_terminator_offset` for shading) in 4.3 and older;
    Cycles' defaults (0.1, 0) where neither holds them."""
    if hasattr(ob, "shadow_terminator_geometry_offset"):
        return (float(ob.shadow_terminator_geometry_offset),
                float(getattr(ob, "shadow_terminator_shading_offset", 0.0)))
    cycles = getattr(ob, "cycles", None)
    return (float(getattr(cycles, "shadow_terminator_geometry_offset", 0.1)),
            float(getattr(cycles, "shadow_terminator_offset", 0.0)))


def motion_blur_position(scene) -> str:
    """Where the shutter sits around the frame (START, CENTER, END): on the
    render settings in Blender 5.0, in Cycles' scene settings before."""
    position = getattr(scene.render, "motion_blur_position", None)
    if position is None:
        position = getattr(getattr(scene, "cycles", None), "motion_blur_position", "CENTER")
    return str(position)


def object_motion(ob) -> tuple[bool, bool, int]:
    """Object > Motion Blur (Cycles' object settings): (blur the transform,
    blur deformation, motion steps); Cycles' defaults (True, True, 1)."""
    cycles = getattr(ob, "cycles", None)
    return (bool(getattr(cycles, "use_motion_blur", True)),
            bool(getattr(cycles, "use_deform_motion", True)),
            max(1, int(getattr(cycles, "motion_steps", 1))))
