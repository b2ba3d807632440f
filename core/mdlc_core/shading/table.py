"""MaterialTable: what the renderer asks of a scene's materials, answered
by running their shader programs on batches of surface points.

Material id -1 (no material) is Blender's default surface: Principled,
grey 0.8. A Material without a program (scene.Material given as
constants, as the core's own tests build them) gets
program.constant_program of its fields.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bsdf.materials import (DEFAULT_SPECULAR, GLASS, MIRROR, ROUGH, SHARP_ROUGHNESS,
                              SurfaceLobes)
from ..bsdf.microfacet import ALPHA_MIN, albedo_tables
from ..scene import Material, Scene
from ..trace.geometry import Geometry
from ..trace.surface import SurfaceHits
from . import opcodes as op
from .inputs import attribute_channel, object_spaces, point_inputs
from .kernel import run_programs
from .program import NEEDS_NORMAL, NEEDS_OBJECT, constant_program, pack

DEFAULT_MATERIAL = Material("(default)", np.full(3, 0.8, np.float32), specular=DEFAULT_SPECULAR)
EYE_RAY = op.RAY_CAMERA
LIGHT_PATH_RAY = op.RAY_DIFFUSE | op.RAY_REFLECTION  # VPL hits, emitters lighting surfaces


@dataclass
class SurfaceShading:
    """The closures of K shaded points: lobes (SurfaceLobes; zero for
    mirrors and glass), normal (K, 3) the shading normal the closures use
    (facing the viewer), base (K, 3) the colour mirrors and glass tint
    with, emission (K, 3) radiance W m^-2 sr^-1, transparency (K, 3) what
    passes straight through, holdout (K,)."""
    lobes: SurfaceLobes
    normal: np.ndarray
    base: np.ndarray
    emission: np.ndarray
    transparency: np.ndarray
    holdout: np.ndarray


def _pack_images(textures) -> tuple[np.ndarray, np.ndarray]:
    """Scene textures as one RGBA float32 array and (I, 3) int64 [offset, W, H]."""
    parts, meta, offset = [], [], 0
    for t in textures:
        px = np.asarray(t.pixels, np.float32)
        h, w = px.shape[:2]
        rgba = np.ones((h, w, 4), np.float32)
        ch = px.shape[2] if px.ndim == 3 else 1
        rgba[..., :min(ch, 4)] = px.reshape(h, w, -1)[..., :4]
        parts.append(rgba.ravel())
        meta.append((offset, w, h))
        offset += rgba.size
    pix = np.concatenate(parts) if parts else np.zeros(4, np.float32)
    return pix, np.array(meta, np.int64).reshape(-1, 3)


class MaterialTable:
    """Per-material programs packed for the kernel, and per-material
    constants that decide how eye rays treat a surface (kind: ROUGH,
    MIRROR, GLASS; ior), indexed by global material id."""

    def __init__(self, scene: Scene):
        self.scene = scene
        mats = list(scene.materials) + [DEFAULT_MATERIAL]
        self.programs = [m.program if m.program is not None else constant_program(
            m.base_color, m.texture, m.metallic, m.roughness, m.specular, m.specular_tint,
            m.emission) for m in mats]
        self.table = pack(self.programs)
        self._bound = (None, None)
        self.pixels, self.image_meta = _pack_images(scene.textures)
        self.a_tab, self.b_tab = albedo_tables()
        metallic = np.clip([m.metallic for m in mats], 0.0, 1.0)
        rough = np.clip([m.roughness for m in mats], 0.0, 1.0)
        specular = np.array([m.specular for m in mats])
        self.has_glossy = bool(((specular > 0) | (metallic > 0)).any())
        sharp = rough < SHARP_ROUGHNESS
        transmission = np.array([m.transmission for m in mats])
        self.kind = np.select([sharp & (transmission >= 1.0), sharp & (metallic >= 1.0)],
                              [GLASS, MIRROR], ROUGH).astype(np.int8)
        self.ior = np.maximum(np.array([m.ior for m in mats], np.float64), 1e-3)
        self.emissive = np.array([p.emissive for p in self.programs], bool)
        self.transparent = np.array([p.transparent for p in self.programs], bool)
        self._needs = [p.needs for p in self.programs]
        self._perturbs = np.array([NEEDS_NORMAL in n for n in self._needs], bool)
        self._spaces = (None, None)

    def _attr_index(self, geometry: Geometry) -> np.ndarray:
        """The programs' attribute channels in this geometry's attributes."""
        key = tuple(sorted(geometry.attribute_channels.items()))
        if self._bound[0] != key:
            names = [a for p in self.programs for a in p.attributes]
            self._bound = (key, np.array([attribute_channel(geometry, a) for a in names],
                                         np.int64))
        return self._bound[1]

    def _object_spaces(self, geometry: Geometry):
        """inputs.ObjectSpaces of this geometry's placements, made once per geometry."""
        if self._spaces[0] is not geometry:
            self._spaces = (geometry, object_spaces(geometry, self.scene.meshes))
        return self._spaces[1]

    def _index(self, material: np.ndarray) -> np.ndarray:
        return np.where(material < 0, len(self.kind) - 1, material)

    def specular_kind(self, material: np.ndarray) -> np.ndarray:
        """ROUGH, MIRROR or GLASS (N,) for material ids (N,)."""
        return self.kind[self._index(material)]

    @property
    def has_specular(self) -> bool:
        return bool((self.kind != ROUGH).any())

    @property
    def has_transparency(self) -> bool:
        return bool(self.transparent.any())

    def run(self, geometry, material, tri, bary, position, normal, gnormal, incoming, back,
            distance, ray: int) -> np.ndarray:
        """The kernel's closure sums (K, OUT_SIZE) at K points."""
        prog = self._index(np.asarray(material)).astype(np.int64)
        needs = frozenset().union(*[self._needs[i] for i in np.unique(prog)]) if len(prog) \
            else frozenset()
        spaces = self._object_spaces(geometry) if NEEDS_OBJECT in needs else None
        x = point_inputs(geometry, spaces, tri, bary, position, normal, gnormal, incoming, back,
                         distance, needs)
        out = np.empty((len(prog), op.OUT_SIZE))
        t = self.table
        f64 = lambda a: np.ascontiguousarray(a, np.float64)
        run_programs(t.code, t.start, t.reg_start, t.registers, t.data, t.data_start,
                     t.image_base, t.image_index, t.attr_base, self._attr_index(geometry),
                     self.pixels,
                     self.image_meta, self.a_tab, self.b_tab, prog, f64(x.P), f64(x.N),
                     f64(x.Ng), f64(x.I), np.ascontiguousarray(x.back, np.bool_),
                     f64(x.smooth), f64(x.attr), f64(x.dattr), f64(x.obj), f64(x.dobj),
                     f64(x.gen), f64(x.dgen), f64(x.dP), f64(x.info), int(ray),
                     np.zeros(max(t.max_registers, 1)), out)
        return out

    def shade(self, sh: SurfaceHits, geometry: Geometry, ray: int = EYE_RAY) -> SurfaceShading:
        """The closures at ray hits sh (of geometry), seen from sh.incoming."""
        out = self.run(geometry, sh.material, sh.triangle, sh.bary, sh.position, sh.normal,
                       sh.geometric_normal, sh.incoming, sh.back, sh.distance, ray)
        mat = self._index(sh.material)
        normal = sh.normal
        perturbed = self._perturbs[mat]
        if perturbed.any():
            n = out[:, op.OUT_NORMAL:op.OUT_NORMAL + 3]
            length = np.linalg.norm(n, axis=1, keepdims=True)
            n = np.where(length > 0, n / np.maximum(length, 1e-300), sh.normal)
            # Keep it in the viewer's hemisphere (Cycles: ensure_valid_reflection).
            facing = np.einsum("ij,ij->i", n, sh.incoming)
            lift = np.maximum(0.01 - facing, 0.0)[:, None]
            n = n + lift * sh.incoming
            n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
            normal = np.where(perturbed[:, None], n, sh.normal)
        return SurfaceShading(self._lobes(out, mat), normal,
                              out[:, op.OUT_BASE:op.OUT_BASE + 3].copy(),
                              out[:, op.OUT_EMISSION:op.OUT_EMISSION + 3].copy(),
                              out[:, op.OUT_TRANSPARENT:op.OUT_TRANSPARENT + 3].copy(),
                              out[:, op.OUT_HOLDOUT].copy())

    def _lobes(self, out: np.ndarray, mat: np.ndarray) -> SurfaceLobes:
        rough = (self.kind[mat] == ROUGH)[:, None]
        diffuse = out[:, op.OUT_DIFFUSE:op.OUT_DIFFUSE + 3] * rough
        f0 = out[:, op.OUT_F0:op.OUT_F0 + 3] * rough
        white = out[:, op.OUT_WHITE] * rough[:, 0]
        weight = out[:, op.OUT_SPEC_WEIGHT]
        alpha = np.where(weight > 0, out[:, op.OUT_ALPHA] / np.where(weight > 0, weight, 1.0),
                         1.0)
        alpha = np.maximum(alpha, ALPHA_MIN)
        glossy_color = out[:, op.OUT_GLOSSY:op.OUT_GLOSSY + 3] * rough
        return SurfaceLobes(diffuse, f0, white, alpha, white > 0, glossy_color)

    def emission_at(self, geometry: Geometry, tri: np.ndarray, bary: np.ndarray,
                    side: float = 1.0) -> np.ndarray:
        """Emitted radiance (K, 3) at points (barycentrics bary (K, 2)) of
        triangles tri, seen along their geometric normal times side, by a
        light path (Light Path: Is Diffuse Ray)."""
        g = geometry
        u, v = bary[:, :1], bary[:, 1:]
        corners = g.vertices[g.triangles[tri]].astype(np.float64)
        p = (1.0 - u - v) * corners[:, 0] + u * corners[:, 1] + v * corners[:, 2]
        ng = g.geometric_normals[tri] * side
        cn = g.corner_normals[tri].astype(np.float64)
        ns = (1.0 - u - v) * cn[:, 0] + u * cn[:, 1] + v * cn[:, 2]
        ns = ns * side / np.maximum(np.linalg.norm(ns, axis=1, keepdims=True), 1e-30)
        out = self.run(g, g.tri_material[tri], tri, bary, p, ns, ng, ng, np.full(len(tri), side < 0),
                       np.ones(len(tri)), LIGHT_PATH_RAY)
        return out[:, op.OUT_EMISSION:op.OUT_EMISSION + 3]
