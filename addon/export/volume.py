"""Volume shaders -> mdlc_core.Medium: what a material's or the world's
Volume output holds, as Cycles' SVM reads it (kernel/svm/closure.h).

- Principled Volume: sigma_s = Density x Color; sigma_a = Density x
  max(1 - Color, 0) x max(1 - sqrt(Absorption Color), 0); Henyey-Greenstein
  Anisotropy; emission Emission Strength x Emission Color plus blackbody
  emission at the Temperature input (export/blackbody.py).
- Volume Scatter: sigma_s = Density x Color, Anisotropy (the
  Henyey-Greenstein phase function only); Volume Absorption: sigma_a =
  Density x (1 - Color); Emission: Strength x Color emitted per metre.
- Add Shader sums them, Mix Shader with a constant factor weighs them;
  anisotropies mix by scattering (luminance).

Sockets are read as constants; a node driving one is warned about and the
socket's own value used. On meshes the Density, Color and Temperature
Attributes find nothing (Cycles looks them up in volume grids only), as in
Cycles.
"""
from __future__ import annotations

import numpy as np
from mdlc_core.scene import LUMINANCE, Medium

from .blackbody import volume_blackbody
from .report import Report

_SHADERS = ("PRINCIPLED_VOLUME", "VOLUME_SCATTER", "VOLUME_ABSORPTION", "EMISSION",
            "ADD_SHADER", "MIX_SHADER")


def _source(socket):
    """The node linked into socket (through reroutes), or None."""
    if not socket.is_linked:
        return None
    node = socket.links[0].from_node
    while node.type == "REROUTE" and node.inputs[0].is_linked:
        node = node.inputs[0].links[0].from_node
    return None if node.type == "REROUTE" else node


class _Parts:
    """Summed coefficients (RGB, 1/m), scattering-weighted anisotropy."""

    def __init__(self):
        self.scattering = np.zeros(3)
        self.absorption = np.zeros(3)
        self.emission = np.zeros(3)
        self.g_weight = 0.0
        self.g_sum = 0.0

    def add(self, weight, scattering=None, absorption=None, emission=None, g=0.0):
        if scattering is not None:
            s = weight * scattering
            self.scattering += s
            self.g_weight += float(s @ LUMINANCE)
            self.g_sum += float(s @ LUMINANCE) * g
        if absorption is not None:
            self.absorption += weight * absorption
        if emission is not None:
            self.emission += weight * emission


def export_medium(owner: str, socket, report: Report) -> Medium | None:
    """The Medium a Volume output socket holds, None when nothing (or
    nothing that scatters, absorbs or emits) is linked to it. owner names
    the material or world in warnings."""
    node = _source(socket)
    if node is None:
        return None
    parts = _Parts()
    _walk(owner, node, 1.0, parts, report, 0)
    medium = Medium(owner, scattering=parts.scattering, absorption=parts.absorption,
                    anisotropy=parts.g_sum / parts.g_weight if parts.g_weight > 0 else 0.0,
                    emission=parts.emission)
    if not (np.any(medium.scattering > 0) or np.any(medium.absorption > 0)
            or np.any(medium.emission > 0)):
        return None
    return medium


def _walk(owner, node, weight, parts: _Parts, report, depth):
    if depth > 16:
        report.warn(f"{owner}: its volume shaders nest too deeply; the rest is ignored")
        return
    kind = node.type
    if kind not in _SHADERS:
        report.warn(f"{owner}: the {node.bl_label} node is not supported as a volume by "
                    "MDLC; it is ignored")
        return

    def value(name, default=0.0):
        socket = node.inputs.get(name)
        if socket is None:
            return default
        if socket.is_linked:
            report.warn(f"{owner}: a node drives the {node.bl_label}'s '{name}'; MDLC uses "
                        "the socket's own value")
        v = socket.default_value
        v = np.array(v[:3], np.float64) if hasattr(v, "__len__") else float(v)
        if not np.all(np.isfinite(v)):
            report.warn(f"{owner}: the {node.bl_label}'s '{name}' is not finite; 0 is used")
            return np.zeros(3) if hasattr(v, "__len__") else 0.0
        return v

    if kind == "ADD_SHADER":
        for socket in node.inputs:
            child = _source(socket)
            if child is not None:
                _walk(owner, child, weight, parts, report, depth + 1)
        return
    if kind == "MIX_SHADER":
        factor = min(max(value("Factor", 0.5), 0.0), 1.0)
        for socket, w in zip(list(node.inputs)[1:3], (1.0 - factor, factor)):
            child = _source(socket)
            if child is not None and w > 0:
                _walk(owner, child, weight * w, parts, report, depth + 1)
        return
    if kind == "EMISSION":
        parts.add(weight, emission=np.maximum(value("Color"), 0.0) * max(value("Strength"), 0.0))
        return
    density = max(value("Density", 1.0), 0.0)
    color = np.maximum(value("Color"), 0.0)
    g = float(np.clip(value("Anisotropy"), -1.0, 1.0)) if kind != "VOLUME_ABSORPTION" else 0.0
    if kind == "VOLUME_ABSORPTION":
        parts.add(weight, absorption=density * np.maximum(1.0 - color, 0.0))
        return
    if kind == "VOLUME_SCATTER":
        phase = getattr(node, "phase", "HENYEY_GREENSTEIN")
        if phase != "HENYEY_GREENSTEIN":
            report.warn(f"{owner}: the {phase.replace('_', '-').title()} phase function is "
                        "rendered as Henyey-Greenstein with the node's Anisotropy")
        parts.add(weight, scattering=density * color, g=g)
        return
    absorption_color = np.sqrt(np.maximum(value("Absorption Color"), 0.0))
    parts.add(weight, scattering=density * color,
              absorption=density * np.maximum(1.0 - color, 0.0)
              * np.maximum(1.0 - absorption_color, 0.0), g=g)
    parts.add(weight, emission=np.maximum(value("Emission Color"), 0.0)
              * max(value("Emission Strength"), 0.0))
    blackbody = value("Blackbody Intensity")
    if blackbody > 0:
        parts.add(weight, emission=volume_blackbody(value("Temperature", 1000.0), blackbody,
                                                    value("Blackbody Tint", np.ones(3))))
