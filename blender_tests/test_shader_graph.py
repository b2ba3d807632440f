"""The shader-graph compiler (addon/export/shader_graph.py): every shader
node type bpy offers is compiled or named in a warning; node values the
compiler folds agree with the core's kernel; textured inputs reach the
closures per point."""
import numpy as np
import pytest

import bpy
from addon.export.material import MaterialExporter
from addon.export.report import Report
from addon.export.shader_nodes import SHADER_NODES, VALUE_NODES
from mdlc_core.shading import opcodes as op

# Nodes that are structure, not values: the compiler walks through them.
STRUCTURE = {"OUTPUT_MATERIAL", "OUTPUT_WORLD", "OUTPUT_LIGHT", "OUTPUT_AOV", "REROUTE",
             "FRAME", "GROUP", "GROUP_INPUT", "GROUP_OUTPUT", "SCRIPT", "CUSTOM"}


def _node_classes():
    """Every shader node type bpy 5.0 registers, by its ShaderNode subclass."""
    out = []
    for name in dir(bpy.types):
        cls = getattr(bpy.types, name)
        try:
            if issubclass(cls, bpy.types.ShaderNode) and cls is not bpy.types.ShaderNode:
                out.append(name)
        except TypeError:
            continue
    return sorted(out)


def _material_with(idname):
    """A material whose surface is fed by a node of type idname: a shader
    output directly, else its first output through an Emission shader."""
    mat = bpy.data.materials.new(idname)
    mat.use_nodes = True
    tree = mat.node_tree
    for n in list(tree.nodes):
        tree.nodes.remove(n)
    out = tree.nodes.new("ShaderNodeOutputMaterial")
    node = tree.nodes.new(idname)
    shader_out = next((s for s in node.outputs if s.type == "SHADER"), None)
    if shader_out is not None:
        tree.links.new(shader_out, out.inputs["Surface"])
    elif node.outputs:
        em = tree.nodes.new("ShaderNodeEmission")
        tree.links.new(node.outputs[0], em.inputs["Color"])
        tree.links.new(em.outputs[0], out.inputs["Surface"])
    return mat, node


def test_every_shader_node_is_compiled_or_warned(scene):
    """The walk: a node that is neither in the compiler's tables nor named
    in a warning would be dropped silently."""
    rendered, warned, silent = [], [], []
    for idname in _node_classes():
        try:
            mat, node = _material_with(idname)
        except RuntimeError:
            continue  # not instantiable in a shader tree (another editor's node)
        if node.type in STRUCTURE or not node.outputs:
            bpy.data.materials.remove(mat)
            continue
        exporter = MaterialExporter()
        report = Report()
        exporter.begin(report)
        exporter.material_id(mat)
        if node.type in VALUE_NODES or node.type in SHADER_NODES:
            rendered.append(node.type)
        elif any(node.bl_label in w for w in report.warnings):
            warned.append(node.type)
        else:
            silent.append((idname, node.type, report.warnings))
        bpy.data.materials.remove(mat)
    assert silent == []
    assert len(set(rendered)) >= 45, sorted(set(rendered))
    assert warned, "no unsupported node met: the walk did not reach the warnings"


def _compiled(mat):
    exporter = MaterialExporter()
    report = Report()
    exporter.begin(report)
    index = exporter.material_id(mat)
    return exporter.materials[index].program, report


def test_constant_graph_folds_to_registers(scene):
    """Math -> Mix -> Principled base colour, all unlinked inputs: the
    compiler folds everything, leaving only the closure, whose block holds
    the values Cycles' formulas give."""
    mat = bpy.data.materials.new("folded")
    mat.use_nodes = True
    tree = mat.node_tree
    bsdf = tree.nodes["Principled BSDF"]
    m = tree.nodes.new("ShaderNodeMath")
    m.operation = "POWER"
    m.inputs[0].default_value, m.inputs[1].default_value = 0.5, 2.0
    mix = tree.nodes.new("ShaderNodeMix")
    mix.data_type = "RGBA"
    mix.blend_type = "MULTIPLY"
    mix.inputs[6].default_value = (0.8, 0.4, 0.2, 1.0)
    mix.inputs[7].default_value = (0.5, 0.5, 1.0, 1.0)
    tree.links.new(m.outputs[0], mix.inputs[0])
    tree.links.new(mix.outputs[2], bsdf.inputs["Base Color"])
    program, report = _compiled(mat)
    ops = [int(c) for c in program.code[:, 0]]
    assert op.MATH not in ops and op.MIX_COLOR not in ops, ops
    assert op.CLOSURE_PRINCIPLED in ops
    block = program.code[ops.index(op.CLOSURE_PRINCIPLED), 2]
    base = program.registers[block:block + 3]
    t = 0.25  # 0.5 ** 2
    want = (1 - t) * np.array([0.8, 0.4, 0.2]) + t * np.array([0.8, 0.4, 0.2]) * [0.5, 0.5, 1.0]
    np.testing.assert_allclose(base, want, rtol=1e-6)  # sockets hold float32
    assert report.warnings == []


def test_muted_node_passes_its_input_through(scene):
    """A muted Invert passes its Color input (Blender's internal link)."""
    mat = bpy.data.materials.new("muted")
    mat.use_nodes = True
    tree = mat.node_tree
    bsdf = tree.nodes["Principled BSDF"]
    inv = tree.nodes.new("ShaderNodeInvert")
    inv.inputs["Color"].default_value = (0.1, 0.2, 0.3, 1.0)
    tree.links.new(inv.outputs[0], bsdf.inputs["Base Color"])
    inv.mute = True
    program, _ = _compiled(mat)
    ops = [int(c) for c in program.code[:, 0]]
    block = program.code[ops.index(op.CLOSURE_PRINCIPLED), 2]
    np.testing.assert_allclose(program.registers[block:block + 3], [0.1, 0.2, 0.3], rtol=1e-6)
    inv.mute = False
    program, _ = _compiled(mat)
    ops = [int(c) for c in program.code[:, 0]]
    block = program.code[ops.index(op.CLOSURE_PRINCIPLED), 2]
    np.testing.assert_allclose(program.registers[block:block + 3], [0.9, 0.8, 0.7], rtol=1e-6)
