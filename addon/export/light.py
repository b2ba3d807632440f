"""Blender light object -> mdlc_core.Light (Cycles' units: watts, W/m^2 for sun)."""
import math

import numpy as np
from mdlc_core.scene import Light

from . import compat


def light_color(light) -> np.ndarray:
    """colour x blackbody tint (if enabled) x 2^exposure, scene-linear RGB,
    as Cycles' sync_light."""
    color = np.array(light.color[:3], np.float64)
    tint = compat.light_temperature_color(light)
    if tint is not None:
        color = color * np.array(tint, np.float64)
    return color * (2.0 ** compat.light_exposure(light))


def export_light(ob, matrix, report):
    """A Light, or None (with a message) when it emits nothing."""
    light = ob.data
    name = ob.name
    if light.type not in ("POINT", "SPOT", "AREA", "SUN"):
        report.warn(f"Light '{name}': type {light.type} is not supported; skipped")
        return None
    energy = float(light.energy)
    if not math.isfinite(energy):
        report.warn(f"Light '{name}': its power is not a finite number; skipped")
        return None
    if energy < 0:
        report.warn(f"Light '{name}' has negative power ({energy:g}); MDLC does not "
                    "render negative light, so it is skipped")
        return None
    color = light_color(light)
    if energy == 0 or not np.any(color > 0):
        report.info(f"Light '{name}' emits nothing (zero power or black colour); skipped")
        return None
    if light.use_nodes and light.node_tree is not None:
        report.warn(f"Light '{name}': light node trees are ignored; using its colour "
                    "and power")
    kw = dict(name=name, kind=light.type, color=color, power=energy,
              matrix=np.array(matrix, np.float64), normalize=compat.light_normalize(light),
              visible_camera=bool(ob.visible_camera), lightgroup=ob.lightgroup)
    if light.type in ("POINT", "SPOT"):
        kw.update(radius=float(light.shadow_soft_size),
                  soft_falloff=compat.light_soft_falloff(light))
    if light.type == "SPOT":
        kw.update(spot_size=float(light.spot_size), spot_blend=float(light.spot_blend))
    if light.type == "AREA":
        kw.update(shape=light.shape, size=float(light.size), size_y=float(light.size_y),
                  spread=float(light.spread))
    if light.type == "SUN":
        kw.update(angle=float(light.angle))
    return Light(**kw)
