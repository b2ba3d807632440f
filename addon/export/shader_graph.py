"""Blender shader node graphs -> mdlc_core shader programs (shading/).

The compiler walks a material's node tree back from the active Material
Output's Surface socket, as Cycles' graph compiler does: shader sockets
become closure instructions scaled by the weights of the Mix Shaders
above them; value sockets become registers, in order of need. It follows
node groups (nested; each use of a group gets its own registers),
reroutes, muted nodes (an output passes its internally linked input
through, as Blender does, else its type's zero) and muted links (the
socket's own value), and folds constants: an instruction whose inputs are
all constants is run once here, by the core's own kernel, and becomes a
constant. What a node does is in shader_nodes.py; anything the compiler
cannot render is named in the material's warnings.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from mdlc_core.shading import opcodes as op
from mdlc_core.shading.kernel import run_programs
from mdlc_core.shading.program import ProgramBuilder, ShaderProgram

WIDTHS = {"VALUE": 1, "INT": 1, "BOOLEAN": 1, "RGBA": 3, "VECTOR": 3}


@dataclass(frozen=True)
class Value:
    """A socket's value: registers [reg, reg + width); const when no
    instruction writes them per point (a folded constant)."""
    reg: int
    width: int
    const: bool


class Frame:
    """One use of a node tree: the tree, the group node that uses it (None
    for the material's own tree) and the frame that group node is in."""

    def __init__(self, tree, node=None, parent=None):
        self.tree, self.node, self.parent = tree, node, parent


class GraphCompiler:
    """Compiles one material. `images(node) -> scene texture index`;
    warn(message) collects what is not rendered."""

    def __init__(self, name: str, warn, images):
        self.name, self._warn, self.images = name, warn, images
        self.b = ProgramBuilder()
        self._values = {}  # (frame id, node name, ctx) -> {output identifier: Value}
        self._unsupported = set()
        self.summary = {}  # what the top closure decides per material (Material fields)

    # -- warnings --
    def warn(self, message: str) -> None:
        self._warn(f"Material '{self.name}': {message}")

    def unsupported(self, node, what: str = "") -> None:
        key = (node.bl_idname, what)
        if key not in self._unsupported:
            self._unsupported.add(key)
            detail = f" ({what})" if what else ""
            self.warn(f"the {node.bl_label} node{detail} is not supported; "
                      "its outputs render as their defaults")

    # -- values --
    def const(self, value) -> Value:
        v = np.atleast_1d(np.asarray(value, np.float64))
        return Value(self.b.const(v), len(v), True)

    def alloc(self, width: int) -> Value:
        return Value(self.b.alloc(width), width, False)

    def values(self, value: Value) -> np.ndarray:
        return np.array(self.b.registers[value.reg:value.reg + value.width])

    def emit(self, opcode: int, args, inputs, outputs, pure: bool = True) -> None:
        """Emit an instruction; run it now when pure and every input is a
        constant (outputs are then constants in the register image)."""
        self.b.emit(opcode, *args)
        if pure and all(v.const for v in inputs):
            self._fold(outputs)

    def _fold(self, outputs) -> None:
        code = np.array([self.b.code.pop()], np.int32)
        regs = np.array(self.b.registers, np.float64)
        out = np.zeros((1, op.OUT_SIZE))
        z3 = np.zeros((1, 3))
        run_programs(code, np.array([0, 1]), np.array([0, len(regs)]), regs.copy(),
                     np.concatenate([np.array(self.b.data, np.float64), np.zeros(1)]),
                     np.zeros(1, np.int64), np.zeros(1, np.int64), np.zeros(1, np.int64),
                     np.zeros(1, np.int64), np.full(1, -1, np.int64), np.zeros(4, np.float32),
                     np.zeros((1, 3), np.int64), np.zeros((2, 2)), np.zeros((2, 2)),
                     np.zeros(1, np.int64), z3, z3, z3, z3, np.zeros(1, np.bool_), z3,
                     np.zeros((1, 1)), np.zeros((1, 2, 1)), z3, np.zeros((1, 2, 3)), z3,
                     np.zeros((1, 2, 3)), np.zeros((1, 2, 3)), np.zeros((1, 5)), 0, regs, out)
        for v in outputs:
            self.b.registers[v.reg:v.reg + v.width] = [float(x) for x in regs[v.reg:v.reg + v.width]]

    def place(self, reg: int, v: Value) -> None:
        """Put v's value into registers from reg: copied into the register
        image when constant, else by a MOVE per point."""
        if v.const:
            self.b.registers[reg:reg + v.width] = [float(x) for x in self.values(v)]
        else:
            self.b.emit(op.MOVE, reg, v.reg, v.width)

    def out(self, width: int, inputs) -> Value:
        """A register block for a pure instruction's output: constant when
        all its inputs are (emit then folds the instruction). Inputs of
        the point (IN_*) and images take `alloc` instead."""
        return Value(self.b.alloc(width), width, all(v.const for v in inputs))

    # -- conversions (Cycles' implicit socket conversions) --
    def convert(self, v: Value, to_type: str) -> Value:
        want = WIDTHS.get(to_type, v.width)
        if want == v.width:
            return v
        if v.width == 1:
            if v.const:
                return self.const(np.full(want, self.values(v)[0]))
            r = self.out(3, [v])
            self.emit(op.COPY3, (r.reg, v.reg, v.reg, v.reg), [v], [r])
            return r
        if want == 1:
            r = self.out(1, [v])
            if to_type in ("VALUE", "INT", "BOOLEAN") and v.width == 3:
                # colour -> float: luminance; vector -> float: the average
                self.emit(op.RGB_TO_BW, (r.reg, v.reg), [v], [r])
            return r
        return Value(v.reg, want, v.const)

    def average(self, v: Value) -> Value:
        """A vector's average (Cycles' vector -> float conversion)."""
        third = self.const(1.0 / 3.0)
        r = self.out(1, [v])
        s = self.out(1, [v])
        self.emit(op.MATH, (0, s.reg, v.reg, v.reg + 1, 0, 0), [v], [s])
        self.emit(op.MATH, (4, r.reg, v.reg + 2, third.reg, s.reg, 0), [v, third, s], [r])
        return r

    # -- the graph --
    def socket_value(self, socket, frame: Frame, ctx: int, default=None) -> Value:
        """The value at an input socket, converted to its type."""
        link = _live_link(socket)
        stype = socket.type
        if link is None:
            if default is not None:
                return default()
            if not hasattr(socket, "default_value"):
                return self.const(np.zeros(WIDTHS.get(stype, 1)))
            value = socket.default_value
            arr = np.atleast_1d(np.asarray(value[:] if hasattr(value, "__len__") else value,
                                           np.float64))
            if stype == "RGBA":
                arr = arr[:3]
            return self.const(arr)
        v = self.output_value(link.from_node, link.from_socket, frame, ctx)
        if link.from_socket.type == "VECTOR" and stype in ("VALUE", "INT", "BOOLEAN"):
            return self.average(v)
        return self.convert(v, stype)

    def input(self, node, key, frame, ctx, default=None) -> Value:
        return self.socket_value(_socket(node.inputs, key), frame, ctx, default)

    def output_value(self, node, socket, frame: Frame, ctx: int) -> Value:
        """The value of an output socket of node (in frame)."""
        from .shader_nodes import VALUE_NODES
        if node.type == "REROUTE":
            return self.socket_value(node.inputs[0], frame, ctx,
                                     default=lambda: self.const(np.zeros(WIDTHS.get(socket.type, 1))))
        if node.mute:
            for link in node.internal_links:
                if link.to_socket.identifier == socket.identifier:
                    return self.convert(self.socket_value(link.from_socket, frame, ctx),
                                        socket.type)
            return self.const(np.zeros(WIDTHS.get(socket.type, 1)))
        if node.type == "GROUP_INPUT":
            outer = frame.node
            if outer is None:
                return self.const(np.zeros(WIDTHS.get(socket.type, 1)))
            inner_index = list(node.outputs).index(socket)
            return self.convert(self.socket_value(outer.inputs[inner_index], frame.parent, ctx),
                                socket.type)
        if node.type == "GROUP":
            return self._group_output(node, socket, frame, ctx)
        key = (id(frame), node.name, ctx)
        outputs = self._values.get(key)
        if outputs is None:
            handler = VALUE_NODES.get(node.type)
            if handler is None:
                self.unsupported(node)
                outputs = {}
            else:
                outputs = handler(self, node, frame, ctx)
            self._values[key] = outputs
        v = outputs.get(socket.identifier)
        if v is None:
            if outputs:
                self.unsupported(node, f"output '{socket.name}'")
            return self.const(np.zeros(WIDTHS.get(socket.type, 1)))
        return v

    def _group_output(self, node, socket, frame, ctx) -> Value:
        tree = node.node_tree
        if tree is None:
            return self.const(np.zeros(WIDTHS.get(socket.type, 1)))
        inner = self._frame(tree, node, frame)
        out = group_output_node(tree)
        if out is None:
            return self.const(np.zeros(WIDTHS.get(socket.type, 1)))
        index = list(node.outputs).index(socket)
        return self.convert(self.socket_value(out.inputs[index], inner, ctx), socket.type)

    def _frame(self, tree, node, parent) -> Frame:
        key = ("frame", id(parent), node.name)
        f = self._values.get(key)
        if f is None:
            f = self._values[key] = Frame(tree, node, parent)
        return f

    # -- closures --
    def closure(self, socket, frame: Frame, weight: Value) -> None:
        """Emit the closures reaching an input shader socket, scaled by weight."""
        from .shader_nodes import SHADER_NODES
        if weight.const and self.values(weight)[0] == 0.0:
            return
        link = _live_link(socket)
        if link is None:
            return
        node, out = link.from_node, link.from_socket
        if out.type != "SHADER":
            self.warn(f"a {out.type.lower()} output of '{node.name}' feeds a shader socket; "
                      "Cycles renders it as emission")
            color = self.convert(self.output_value(node, out, frame, 0), "RGBA")
            self.b.emissive = True
            self.emit(op.CLOSURE_EMISSION, (weight.reg, color.reg, self.const(1.0).reg),
                      [], [], pure=False)
            return
        if node.type == "REROUTE":
            return self.closure(node.inputs[0], frame, weight)
        if node.mute:
            for l in node.internal_links:
                if l.to_socket.identifier == out.identifier:
                    return self.closure(l.from_socket, frame, weight)
            return
        if node.type == "GROUP":
            if node.node_tree is None:
                return
            inner = self._frame(node.node_tree, node, frame)
            g = group_output_node(node.node_tree)
            if g is not None:
                self.closure(g.inputs[list(node.outputs).index(out)], inner, weight)
            return
        if node.type == "GROUP_INPUT":
            if frame.node is not None:
                index = list(node.outputs).index(out)
                self.closure(frame.node.inputs[index], frame.parent, weight)
            return
        handler = SHADER_NODES.get(node.type)
        if handler is None:
            self.unsupported(node)
            return
        handler(self, node, frame, weight)

    def scale(self, weight: Value, factor: Value, inverse: bool = False) -> Value:
        """weight x factor (or x (1 - factor)), factor clamped to [0, 1]."""
        f = self.out(1, [factor])
        self.emit(op.MATH, (0, f.reg, factor.reg, self.const(0.0).reg, 0, 1), [factor], [f])
        if inverse:
            g = self.out(1, [f])
            self.emit(op.MATH, (1, g.reg, self.const(1.0).reg, f.reg, 0, 0), [f], [g])
            f = g
        r = self.out(1, [weight, f])
        self.emit(op.MATH, (2, r.reg, weight.reg, f.reg, 0, 0), [weight, f], [r])
        return r

    def compile_surface(self, socket, tree) -> ShaderProgram:
        self.closure(socket, Frame(tree), self.const(1.0))
        return self.b.build()


def _socket(sockets, key):
    if isinstance(key, int):
        return sockets[key]
    s = sockets.get(key)
    if s is None:
        raise KeyError(key)
    return s


def _live_link(socket):
    """The link feeding an input socket, or None (unlinked, muted or invalid)."""
    if not socket.is_linked:
        return None
    for link in socket.links:
        if link.is_muted or not link.is_valid:
            continue
        return link
    return None


def group_output_node(tree):
    outs = [n for n in tree.nodes if n.type == "GROUP_OUTPUT"]
    for n in outs:
        if n.is_active_output:
            return n
    return outs[0] if outs else None
