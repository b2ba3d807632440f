"""Blender materials -> mdlc_core.Material (Lambert base, GGX specular
layer, emission), with image textures.

Read from the node tree: Principled BSDF 'Base Color' or Diffuse BSDF
'Color', a constant or an Image Texture feeding it; Principled 'Metallic',
'Roughness', 'IOR', 'Specular IOR Level' and 'Specular Tint' as constants
(F0 = ((IOR - 1) / (IOR + 1))^2 x 2 x level, as Cycles scales it); emission
from an Emission shader or Principled 'Emission Color' x 'Emission Strength'
(radiance, as in Cycles). Anything else falls back to the viewport colour
with a warning. Missing images render magenta, as in Cycles.
"""
import numpy as np
from mdlc_core.bsdf.materials import SHARP_ROUGHNESS
from mdlc_core.bsdf.textures import srgb_to_linear
from mdlc_core.scene import Material, Texture

from .report import Report
from .volume import export_medium

MISSING_TEXTURE = np.array([1.0, 0.0, 1.0], np.float32)
_SHADERS = {"BSDF_PRINCIPLED": "Base Color", "BSDF_DIFFUSE": "Color"}
_LINEAR_SPACES = {"Linear Rec.709", "Non-Color", "Linear", "Raw", "Linear CIE-XYZ E",
                  "Scene Linear"}


def _output(tree):
    """The Material Output node Cycles renders with, or None."""
    outs = [n for n in tree.nodes if n.type == "OUTPUT_MATERIAL"]
    for n in outs:
        if n.is_active_output and n.target in ("ALL", "CYCLES"):
            return n
    return outs[0] if outs else None


def _has_surface(mat) -> bool:
    """Whether the material has a surface shader (without nodes: yes)."""
    if not mat.use_nodes or mat.node_tree is None:
        return True
    surface = _output_surface(mat.node_tree)
    return surface is not None and surface.is_linked


def _output_surface(tree):
    out = _output(tree)
    return out.inputs["Surface"] if out is not None else None


def _linked_node(socket):
    if not socket.is_linked:
        return None
    node = socket.links[0].from_node
    while node.type == "REROUTE" and node.inputs[0].is_linked:
        node = node.inputs[0].links[0].from_node
    return node


class MaterialExporter:
    """The scene's material and texture tables, each datablock converted
    once and kept between exports of one scene: `forget` marks edited
    materials for conversion again (in place, keeping their ids), and a
    material's warnings are replayed into each export that uses it."""

    def __init__(self):
        self.materials = []  # mdlc_core Material, by global material id
        self.textures = []  # mdlc_core Texture, by index
        self.media = []  # mdlc_core Medium, by index (Material.volume)
        self._medium_of = {}  # material id -> its index in media
        self.converted = 0  # conversions so far (for tests and statistics)
        self._materials = {}  # original material pointer -> id
        self._warnings = {}  # id -> warnings of its conversion
        self._stale = set()  # ids to convert again when next used
        self._images = {}
        self._used = set()
        self.report = None

    def begin(self, report):
        """Start an export whose messages go to `report`."""
        self.report = report
        self._used = set()

    def forget(self, materials=None):
        """Convert these materials (original pointers) again when next used;
        None: every material, and reload every image."""
        if materials is None:
            self._stale = set(self._materials.values())
            self._images = {}
        else:
            self._stale |= {self._materials[k] for k in materials if k in self._materials}

    def material_id(self, mat) -> int:
        if mat is None:
            return -1
        key = mat.original.as_pointer() if mat.original else mat.as_pointer()
        index = self._materials.get(key)
        if index is None or index in self._stale:
            outer, self.report = self.report, Report()
            try:
                material = self._convert(mat)
                medium = self._volume(mat)
            finally:
                warnings, self.report = self.report.warnings, outer
            if index is None:
                index = self._materials[key] = len(self.materials)
                self.materials.append(material)
            else:
                self.materials[index] = material
                self._stale.discard(index)
            self._set_medium(index, material, medium, _has_surface(mat))
            self._warnings[index] = warnings
            self.converted += 1
        if index not in self._used:
            self._used.add(index)
            for message in self._warnings[index]:
                self.report.warn(message)
        return index

    def _volume(self, mat):
        """The Medium of the material's Volume output, or None."""
        if not mat.use_nodes or mat.node_tree is None:
            return None
        output = _output(mat.node_tree)
        socket = output.inputs.get("Volume") if output is not None else None
        if socket is None:
            return None
        return export_medium(f"Material '{mat.name}'", socket, self.report)

    def _set_medium(self, index: int, material: Material, medium, surface: bool) -> None:
        """Give material (id index) its medium, reusing the medium slot of
        an earlier conversion; a volume without a surface shader only
        bounds its medium."""
        if medium is None:
            return
        slot = self._medium_of.get(index)
        if slot is None:
            slot = self._medium_of[index] = len(self.media)
            self.media.append(medium)
        else:
            self.media[slot] = medium
        material.volume = slot
        material.surface = surface

    def _convert(self, mat) -> Material:
        fallback = Material(mat.name, np.array(mat.diffuse_color[:3], np.float32))
        if not mat.use_nodes or mat.node_tree is None:
            return fallback
        surface = _output_surface(mat.node_tree)
        shader = _linked_node(surface) if surface is not None else None
        if shader is None:
            return Material(mat.name, np.zeros(3, np.float32))  # no surface: black, as Cycles
        if shader.type == "EMISSION":
            return Material(mat.name, np.zeros(3, np.float32),
                            emission=self._emission(mat, shader, "Color", "Strength"))
        if shader.type not in _SHADERS:
            self.report.warn(f"Material '{mat.name}': the {shader.bl_label} shader is not "
                             "supported yet; rendered as diffuse with its viewport colour")
            return fallback
        extra = {}
        if shader.type == "BSDF_PRINCIPLED":
            extra = self._principled(mat, shader)
            extra["emission"] = self._emission(mat, shader, "Emission Color",
                                               "Emission Strength")
        socket = shader.inputs[_SHADERS[shader.type]]
        color = np.array(socket.default_value[:3], np.float32)
        source = _linked_node(socket)
        if source is None:
            return Material(mat.name, color, **extra)
        if source.type == "TEX_IMAGE":
            return Material(mat.name, np.ones(3, np.float32), self._texture(mat, source), **extra)
        if source.type == "RGB":
            return Material(mat.name, np.array(source.outputs[0].default_value[:3], np.float32),
                            **extra)
        self.report.warn(f"Material '{mat.name}': a {source.bl_label} node drives "
                         f"'{socket.name}'; MDLC uses the socket's own colour")
        return Material(mat.name, color, **extra)

    def _emission(self, mat, node, color_name, strength_name) -> np.ndarray:
        """Emitted radiance colour x strength (W m^-2 sr^-1), from the sockets'
        own values (a warning if nodes drive them)."""
        color, strength = node.inputs[color_name], node.inputs[strength_name]
        if color.is_linked or strength.is_linked:
            self.report.warn(f"Material '{mat.name}': nodes driving its emission are not "
                             "supported yet; using the sockets' own values")
        value = np.array(color.default_value[:3], np.float64) * float(strength.default_value)
        if not np.isfinite(value).all() or (value < 0).any():
            self.report.warn(f"Material '{mat.name}': emission must be finite and "
                             "non-negative; ignored")
            return np.zeros(3, np.float32)
        return value.astype(np.float32)

    def _principled(self, mat, node) -> dict:
        """The specular layer's constants; warnings for what is not modelled."""
        def value(name):
            socket = node.inputs[name]
            if socket.is_linked:
                self.report.warn(f"Material '{mat.name}': nodes driving '{name}' are not "
                                 "supported yet; using the socket's own value")
            return socket.default_value

        metallic = float(np.clip(value("Metallic"), 0.0, 1.0))
        roughness = float(np.clip(value("Roughness"), 0.0, 1.0))
        ior = max(float(value("IOR")), 1.0)
        level = max(float(value("Specular IOR Level")), 0.0)
        f0 = min(((ior - 1.0) / (ior + 1.0)) ** 2 * 2.0 * level, 1.0)
        tint = np.array(value("Specular Tint")[:3], np.float32)
        trans = node.inputs["Transmission Weight"]
        transmission = float(np.clip(value("Transmission Weight"), 0.0, 1.0))
        sharp = roughness < SHARP_ROUGHNESS
        if transmission >= 1.0 and sharp:
            pass  # clear glass: eye rays refract through it
        elif trans.is_linked or transmission > 0.0:
            self.report.warn(f"Material '{mat.name}': only clear glass (Transmission Weight "
                             f"1, Roughness under {SHARP_ROUGHNESS}) is rendered; this "
                             "transmission is rendered as opaque")
        elif metallic >= 1.0 and sharp:
            pass  # a perfect mirror: eye rays reflect off it
        elif roughness < 0.1 and (metallic > 0 or f0 > 0):
            self.report.warn(f"Material '{mat.name}': roughness below 0.1 is rendered as 0.1 "
                             "(except perfect mirrors and clear glass: metallic or "
                             f"transmission 1 with roughness under {SHARP_ROUGHNESS})")
        return dict(metallic=metallic, roughness=roughness, specular=f0, specular_tint=tint,
                    transmission=transmission, ior=ior)

    def _texture(self, mat, node) -> int:
        image = node.image
        key = image.as_pointer() if image is not None else None
        if key in self._images:
            return self._images[key]
        pixels = image_pixels(image, self.report, f"Material '{mat.name}'")
        interpolation = "Closest" if node.interpolation == "Closest" else "Linear"
        name = image.name if image is not None else "(none)"
        self._images[key] = len(self.textures)
        self.textures.append(Texture(name, pixels, interpolation))
        return self._images[key]


def image_pixels(image, report, owner: str) -> np.ndarray:
    """(H, W, 3) scene-linear pixels of an image (rows bottom-up), or a 1x1
    magenta with a warning naming `owner` when it is missing."""
    missing = MISSING_TEXTURE.reshape(1, 1, 3).copy()
    if image is None:
        report.warn(f"{owner}: an image texture node has no image (rendered magenta)")
        return missing
    w, h = image.size[0], image.size[1]
    if w == 0 or h == 0 or not image.has_data and not _load(image):
        report.warn(f"{owner}: image '{image.name}' could not be loaded from "
                    f"'{image.filepath}' (rendered magenta)")
        return missing
    w, h = image.size[0], image.size[1]
    ch = image.channels
    buf = np.empty(w * h * ch, np.float32)
    image.pixels.foreach_get(buf)
    rgb = buf.reshape(h, w, ch)[..., :3]
    if ch == 1:
        rgb = np.repeat(buf.reshape(h, w, 1), 3, axis=2)
    space = image.colorspace_settings.name
    if not image.is_float and space == "sRGB":
        rgb = srgb_to_linear(rgb)
    elif space not in _LINEAR_SPACES and space != "sRGB":
        report.warn(f"Image '{image.name}': colour space '{space}' is read as linear")
    return np.ascontiguousarray(rgb, np.float32)


def _load(image) -> bool:
    try:
        image.reload() if image.source == "FILE" else None
        _ = image.pixels[0]
    except Exception:
        return False
    return bool(image.has_data) and image.size[0] > 0
