"""Blender materials -> mdlc_core.Material: the surface's node graph
compiled into a shader program (shader_graph.py), plus the per-material
summary the core decides mirrors and glass by; image textures; the
volume output (volume.py). A material without nodes renders its viewport
colour. Missing images render magenta, as in Cycles.
"""
import numpy as np
from mdlc_core.bsdf.materials import DEFAULT_SPECULAR, SHARP_ROUGHNESS
from mdlc_core.bsdf.textures import srgb_to_linear
from mdlc_core.scene import Material, Texture

from .report import Report
from .shader_graph import GraphCompiler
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
        compiler = GraphCompiler(mat.name, self.report.warn, lambda node: self._texture(mat, node))
        program = compiler.compile_surface(surface, mat.node_tree)
        output = _output(mat.node_tree)
        displacement = output.inputs.get("Displacement") if output is not None else None
        if displacement is not None and displacement.is_linked:
            self.report.warn(f"Material '{mat.name}': the Displacement output is not rendered yet")
        if program.transparent:
            self.report.warn(f"Material '{mat.name}': transparent surfaces are seen through by "
                             "eye rays; shadows and light paths treat them as opaque")
        return Material(mat.name, program=program, **self._summary(mat, shader))

    def _summary(self, mat, shader) -> dict:
        """The Material fields that decide per material how eye rays treat
        it (mirror, glass) and whether it has a glossy lobe, from the
        shader at the output when its sockets are constants."""
        def const(name, default):
            s = shader.inputs.get(name)
            if s is None or s.is_linked:
                return None
            return float(s.default_value)

        if shader.type == "BSDF_PRINCIPLED":
            metallic, roughness = const("Metallic", 0.0), const("Roughness", 0.5)
            transmission, ior = const("Transmission Weight", 0.0), const("IOR", 1.5)
            level = const("Specular IOR Level", 0.5)
            f0 = 0.04 if level is None or ior is None else min(
                ((max(ior, 1.0) - 1.0) / (max(ior, 1.0) + 1.0)) ** 2 * 2.0 * max(level, 0.0), 1.0)
            glossy = f0 > 0 or metallic is None or metallic > 0
            rough = 0.5 if roughness is None else float(np.clip(roughness, 0, 1))
            metal = 0.0 if metallic is None else float(np.clip(metallic, 0, 1))
            trans = 0.0 if transmission is None else float(np.clip(transmission, 0, 1))
            self._principled_warnings(mat, shader, metal, rough, trans, f0)
            return dict(metallic=metal, roughness=rough, specular=f0 if glossy else 0.0,
                        transmission=trans, ior=max(ior or 1.5, 1.0))
        if shader.type in ("BSDF_GLASS", "BSDF_REFRACTION"):
            roughness, ior = const("Roughness", 0.0), const("IOR", 1.45)
            if roughness is not None and roughness < SHARP_ROUGHNESS:
                return dict(roughness=0.0, transmission=1.0, ior=max(ior or 1.45, 1.0))
        if shader.type in ("BSDF_GLOSSY", "BSDF_ANISOTROPIC"):
            roughness = const("Roughness", 0.5)
            if roughness is not None and roughness < SHARP_ROUGHNESS:
                return dict(roughness=0.0, metallic=1.0, specular=1.0)
            return dict(specular=1.0, roughness=roughness if roughness is not None else 0.5)
        glossy = any(n.type in ("BSDF_PRINCIPLED", "BSDF_GLOSSY", "BSDF_ANISOTROPIC")
                     for n in mat.node_tree.nodes)
        return dict(specular=DEFAULT_SPECULAR if glossy else 0.0)

    def _principled_warnings(self, mat, node, metallic, roughness, transmission, f0):
        trans = node.inputs["Transmission Weight"]
        sharp = roughness < SHARP_ROUGHNESS and not node.inputs["Roughness"].is_linked
        if transmission >= 1.0 and sharp:
            pass  # clear glass: eye rays refract through it
        elif trans.is_linked or transmission > 0.0:
            self.report.warn(f"Material '{mat.name}': only clear glass (Transmission Weight "
                             f"1, Roughness under {SHARP_ROUGHNESS}) is rendered; this "
                             "transmission is rendered as opaque")
        elif metallic >= 1.0 and sharp:
            pass  # a perfect mirror: eye rays reflect off it
        elif (roughness < 0.1 and not node.inputs["Roughness"].is_linked
              and (metallic > 0 or f0 > 0)):
            self.report.warn(f"Material '{mat.name}': roughness below 0.1 is rendered as 0.1 "
                             "(except perfect mirrors and clear glass: metallic or "
                             f"transmission 1 with roughness under {SHARP_ROUGHNESS})")

    def _texture(self, mat, node) -> int:
        image = node.image
        key = image.as_pointer() if image is not None else None
        if key in self._images:
            return self._images[key]
        pixels = image_pixels(image, self.report, f"Material '{mat.name}'", alpha=True)
        interpolation = "Closest" if node.interpolation == "Closest" else "Linear"
        name = image.name if image is not None else "(none)"
        self._images[key] = len(self.textures)
        self.textures.append(Texture(name, pixels, interpolation))
        return self._images[key]


def image_pixels(image, report, owner: str, alpha: bool = False) -> np.ndarray:
    """(H, W, 3) scene-linear pixels of an image (rows bottom-up), or with
    alpha (H, W, 4) RGBA, straight alpha; a 1x1 magenta with a warning
    naming `owner` when it is missing."""
    missing = MISSING_TEXTURE.reshape(1, 1, 3).copy()
    if alpha:
        missing = np.concatenate([missing, np.ones((1, 1, 1), np.float32)], -1)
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
    a = buf.reshape(h, w, ch)[..., 3:4] if ch == 4 else np.ones((h, w, 1), np.float32)
    space = image.colorspace_settings.name
    if not image.is_float and space == "sRGB":
        rgb = srgb_to_linear(rgb)
    elif space not in _LINEAR_SPACES and space != "sRGB":
        report.warn(f"Image '{image.name}': colour space '{space}' is read as linear")
    if alpha:
        return np.ascontiguousarray(np.concatenate([rgb, a], -1), np.float32)
    return np.ascontiguousarray(rgb, np.float32)


def _load(image) -> bool:
    try:
        image.reload() if image.source == "FILE" else None
        _ = image.pixels[0]
    except Exception:
        return False
    return bool(image.has_data) and image.size[0] > 0


def _tree_needs_tangents(tree, seen) -> bool:
    if tree is None or tree.as_pointer() in seen:
        return False
    seen.add(tree.as_pointer())
    for n in tree.nodes:
        if n.type == "NORMAL_MAP" and n.space == "TANGENT":
            return True
        if n.type == "GROUP" and _tree_needs_tangents(n.node_tree, seen):
            return True
    return False


def needs_tangents(ob) -> bool:
    """Whether a material of the object has a tangent-space Normal Map."""
    seen = set()
    return any(s.material is not None and s.material.use_nodes
               and _tree_needs_tangents(s.material.node_tree, seen)
               for s in getattr(ob, "material_slots", ()))
