"""Shader programs (one per material) and the packed table the kernel reads.

A ShaderProgram is what the add-on's compiler (or `constant_program` for a
Material given as constants) makes of a material: instructions (K,
opcodes.WIDTH) int32, the register image (R,) float64 every evaluation
starts from (constants included), data (D,) float64 (colour ramps and
curves baked to tables, as Cycles bakes them) and images (the Scene
texture indices its TEX_IMAGE instructions name, local to the program).
`needs` names the per-point inputs it reads (NEEDS_*), so a batch computes
only those.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import opcodes as op
from .ops_color import MIX_MODES

NEEDS_ATTRIBUTES = "attributes"
NEEDS_OBJECT = "object"          # object-space and generated coordinates
NEEDS_INFO = "info"              # Object Info (location, random)
NEEDS_BUMP = "bump"              # the bump differentials
NEEDS_NORMAL = "normal"            # a closure reads a normal other than N


@dataclass
class ShaderProgram:
    code: np.ndarray
    registers: np.ndarray
    data: np.ndarray = field(default_factory=lambda: np.zeros(0))
    images: list = field(default_factory=list)
    attributes: list = field(default_factory=list)
    needs: frozenset = frozenset()
    emissive: bool = False
    transparent: bool = False

    def __post_init__(self):
        self.code = np.ascontiguousarray(np.asarray(self.code, np.int32).reshape(-1, op.WIDTH))
        self.registers = np.ascontiguousarray(self.registers, np.float64)
        self.data = np.ascontiguousarray(self.data, np.float64)


class ProgramBuilder:
    """Registers and instructions of one program, allocated in order: a
    small assembler the compilers share."""

    def __init__(self):
        self.registers: list[float] = []
        self.code: list[list[int]] = []
        self.data: list[float] = []
        self.images: list[int] = []
        self.attributes: list[str] = []
        self.needs: set[str] = set()
        self.emissive = False
        self.transparent = False

    def alloc(self, width: int = 1, value=0.0) -> int:
        start = len(self.registers)
        values = np.broadcast_to(np.asarray(value, np.float64), (width,))
        self.registers.extend(float(v) for v in values)
        return start

    def const(self, value) -> int:
        v = np.atleast_1d(np.asarray(value, np.float64))
        return self.alloc(len(v), v)

    def emit(self, opcode: int, *args: int) -> None:
        if len(args) > op.WIDTH - 1:
            raise ValueError(f"opcode {opcode}: {len(args)} arguments")
        self.code.append([opcode, *[int(a) for a in args]] + [0] * (op.WIDTH - 1 - len(args)))

    def add_data(self, values) -> int:
        start = len(self.data)
        self.data.extend(float(v) for v in np.ravel(values))
        return start

    def image(self, texture: int) -> int:
        if texture not in self.images:
            self.images.append(texture)
        return self.images.index(texture)

    def attribute(self, name: str) -> int:
        """The program-local index of a named attribute."""
        self.needs.add(NEEDS_ATTRIBUTES)
        if name not in self.attributes:
            self.attributes.append(name)
        return self.attributes.index(name)

    def build(self) -> ShaderProgram:
        return ShaderProgram(np.array(self.code, np.int32).reshape(-1, op.WIDTH),
                             np.array(self.registers), np.array(self.data),
                             list(self.images), list(self.attributes), frozenset(self.needs),
                             self.emissive, self.transparent)


def constant_program(base_color, texture: int, metallic: float, roughness: float,
                     specular: float, tint, emission) -> ShaderProgram:
    """The program of a Material given as constants (scene.Material's
    fields): a Principled closure whose base colour is `base_color`, times
    the texture at the active UV map when texture >= 0. `specular` is the
    dielectric F0 (0.04 at Principled's defaults); Specular IOR Level is
    set so that the closure's F0 is exactly it."""
    b = ProgramBuilder()
    block = b.alloc(op.PRINCIPLED_SIZE)
    regs = b.registers
    regs[block + op.P_BASE: block + op.P_BASE + 3] = [float(c) for c in base_color]
    regs[block + op.P_METALLIC] = float(metallic)
    regs[block + op.P_ROUGHNESS] = float(roughness)
    regs[block + op.P_IOR] = 1.5
    regs[block + op.P_ALPHA] = 1.0
    regs[block + op.P_SPECULAR_LEVEL] = float(specular) / (2.0 * 0.04)
    regs[block + op.P_SPECULAR_TINT: block + op.P_SPECULAR_TINT + 3] = [float(c) for c in tint]
    regs[block + op.P_EMISSION: block + op.P_EMISSION + 3] = [float(c) for c in emission]
    regs[block + op.P_EMISSION_STRENGTH] = 1.0
    regs[block + op.P_COAT_IOR] = 1.5
    regs[block + op.P_COAT_TINT: block + op.P_COAT_TINT + 3] = [1.0, 1.0, 1.0]
    regs[block + op.P_COAT_ROUGHNESS] = 0.03
    b.emit(op.IN_NORMAL, block + op.P_NORMAL, 0)
    if texture >= 0:
        uv = b.alloc(3)
        b.emit(op.IN_ATTR, uv, 0, b.attribute("uv:"), 2)
        color, alpha = b.alloc(3), b.alloc(1)
        b.emit(op.TEX_IMAGE, color, alpha, uv, b.image(texture), op.INTERP_LINEAR)
        b.emit(op.MIX_COLOR, MIX_MODES.index("MULTIPLY"), block + op.P_BASE, b.const(1.0), block + op.P_BASE,
               color, 0, 0)
    one = b.const(1.0)
    b.emit(op.CLOSURE_PRINCIPLED, one, block)
    b.emissive = bool(np.any(np.asarray(emission) > 0))
    return b.build()



@dataclass
class ProgramTable:
    """Every program of a scene packed for the kernel: code (K, WIDTH),
    start (P + 1,) each program's first instruction, reg_start (P + 1,),
    registers (sum R,), data, image_base (P,) offset of a program's image
    indices into image_index, image_index (scene texture per program-local
    image), attr_base (P,) offset of a program's attributes in the
    concatenation of every program's `attributes` (a geometry's channels
    for them: shading.table.MaterialTable), max_registers."""
    code: np.ndarray
    start: np.ndarray
    reg_start: np.ndarray
    registers: np.ndarray
    data: np.ndarray
    data_start: np.ndarray
    image_base: np.ndarray
    image_index: np.ndarray
    attr_base: np.ndarray
    max_registers: int


def pack(programs: list[ShaderProgram]) -> ProgramTable:
    """Pack programs for the kernel."""
    code = np.concatenate([p.code for p in programs]) if programs else np.zeros((0, op.WIDTH))
    lengths = np.array([len(p.code) for p in programs], np.int64)
    regs = np.array([len(p.registers) for p in programs], np.int64)
    data = np.array([len(p.data) for p in programs], np.int64)
    images = np.array([len(p.images) for p in programs], np.int64)
    attrs = np.array([len(p.attributes) for p in programs], np.int64)

    def starts(n):
        return np.concatenate([[0], np.cumsum(n)]).astype(np.int64)
    cat = (lambda parts, dtype: np.concatenate(parts).astype(dtype) if parts
           else np.zeros(0, dtype))
    return ProgramTable(
        code=np.ascontiguousarray(code, np.int32), start=starts(lengths),
        reg_start=starts(regs), registers=cat([p.registers for p in programs], np.float64),
        data=cat([p.data for p in programs] + [np.zeros(1)], np.float64),
        data_start=starts(data),
        image_base=starts(images)[:-1], image_index=cat(
            [np.asarray(p.images, np.int64) for p in programs] + [np.zeros(0)], np.int64),
        attr_base=starts(attrs)[:-1],
        max_registers=int(regs.max()) if len(regs) else 1)
