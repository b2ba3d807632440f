"""What each Blender shader node compiles to (the table the README's list
of supported nodes is generated from, tools/docs.sh).

VALUE_NODES: node type -> handler(compiler, node, frame, ctx) returning
{output identifier: Value}; SHADER_NODES: node type -> handler(compiler,
node, frame, weight) emitting closures. Node behaviour follows Cycles
(intern/cycles/scene/shader_nodes.cpp, kernel/svm/): unlinked texture
vectors default to the active UV map (Image Texture) or Generated
coordinates (procedural textures), unlinked normals to the shading normal.
"""
from __future__ import annotations

import numpy as np
from mdlc_core.shading import opcodes as op
from mdlc_core.shading.ops_color import (COLOR_MODES, MAP_RANGE_MODES, MATH_MODES, MIX_MODES,
                                         VECTOR_MATH_MODES)
from mdlc_core.shading.ops_texture import GRADIENT_MODES
from mdlc_core.shading.program import NEEDS_BUMP, NEEDS_INFO, NEEDS_NORMAL, NEEDS_OBJECT

RAMP_SIZE = 256  # entries of a baked colour ramp (Cycles' RAMP_TABLE_SIZE)


def _outputs(node, **values):
    """{identifier: Value} from output names."""
    return {node.outputs[name].identifier: v for name, v in values.items()
            if name in node.outputs}


def _normal_input(c, node, frame, ctx, name="Normal"):
    socket = node.inputs.get(name)
    if socket is not None and socket.is_linked:
        c.b.needs.add(NEEDS_NORMAL)
    return c.socket_value(socket, frame, ctx, default=lambda: shading_normal(c)) \
        if socket is not None else shading_normal(c)


def shading_normal(c):
    v = c.alloc(3)
    c.emit(op.IN_NORMAL, (v.reg, 0), [], [v], pure=False)
    return v


def _input_op(c, opcode, width, *args):
    v = c.alloc(width)
    c.emit(opcode, (v.reg, *args), [], [v], pure=False)
    return v


def uv_map(c, name: str, ctx: int):
    v = c.alloc(3)
    c.b.registers[v.reg + 2] = 0.0
    c.emit(op.IN_ATTR, (v.reg, ctx, c.b.attribute(f"uv:{name}"), 2), [], [v], pure=False)
    return v


def generated(c, ctx):
    c.b.needs.add(NEEDS_OBJECT)
    return _input_op(c, op.IN_GENERATED, 3, ctx)


# -- inputs --
def tex_coord(c, node, frame, ctx):
    out = {}
    for s in node.outputs:
        if not s.is_linked:
            continue
        name = s.name
        if name == "Generated":
            v = generated(c, ctx)
        elif name == "UV":
            v = uv_map(c, "", ctx)
        elif name == "Object":
            if node.object is not None:
                c.warn("Texture Coordinate's Object output from another object is rendered "
                       "in this object's own coordinates")
            c.b.needs.add(NEEDS_OBJECT)
            v = _input_op(c, op.IN_OBJECT, 3, ctx)
        elif name == "Normal":
            c.warn("Texture Coordinate's Normal output is rendered in world space")
            v = shading_normal(c)
        elif name == "Reflection":
            n, i = shading_normal(c), _input_op(c, op.IN_INCOMING, 3, 0)
            neg = c.alloc(3)
            c.emit(op.VECTOR_MATH, (VECTOR_MATH_MODES.index("SCALE"), neg.reg, c.alloc(1).reg,
                                    i.reg, i.reg, i.reg, c.const(-1.0).reg), [i], [neg], pure=False)
            v = c.alloc(3)
            c.emit(op.VECTOR_MATH, (VECTOR_MATH_MODES.index("REFLECT"), v.reg, c.alloc(1).reg,
                                    neg.reg, n.reg, n.reg, n.reg), [neg, n], [v], pure=False)
        else:
            c.unsupported(node, f"output '{name}'")
            continue
        out[s.identifier] = v
    return out


def uvmap_node(c, node, frame, ctx):
    return _outputs(node, UV=uv_map(c, node.uv_map, ctx))


def geometry_node(c, node, frame, ctx):
    out = {}
    for s in node.outputs:
        if not s.is_linked:
            continue
        if s.name == "Position":
            v = _input_op(c, op.IN_POSITION, 3, ctx)
        elif s.name == "Normal":
            v = shading_normal(c)
        elif s.name == "True Normal":
            v = _input_op(c, op.IN_GNORMAL, 3, 0)
        elif s.name == "Incoming":
            v = _input_op(c, op.IN_INCOMING, 3, 0)
        elif s.name == "Backfacing":
            v = _input_op(c, op.IN_BACKFACING, 1)
        else:
            c.unsupported(node, f"output '{s.name}'")
            continue
        out[s.identifier] = v
    return out


def color_attribute(c, node, frame, ctx):
    v = c.alloc(4)
    c.emit(op.IN_ATTR, (v.reg, ctx, c.b.attribute(f"color:{node.layer_name}"), 4), [], [v],
           pure=False)
    return _outputs(node, Color=type(v)(v.reg, 3, False), Alpha=type(v)(v.reg + 3, 1, False))


def attribute_node(c, node, frame, ctx):
    if node.attribute_type != "GEOMETRY":
        c.unsupported(node, f"type {node.attribute_type}")
        return {}
    v = c.alloc(4)
    c.emit(op.IN_ATTR, (v.reg, ctx, c.b.attribute(f"any:{node.attribute_name}"), 4), [], [v],
           pure=False)
    Val = type(v)
    avg = c.average(Val(v.reg, 3, False))
    return _outputs(node, Color=Val(v.reg, 3, False), Vector=Val(v.reg, 3, False), Fac=avg,
                    Alpha=Val(v.reg + 3, 1, False))


def object_info(c, node, frame, ctx):
    loc, rnd, index = c.alloc(3), c.alloc(1), c.alloc(1)
    c.b.needs.add(NEEDS_INFO)
    c.emit(op.IN_OBJECT_INFO, (loc.reg, rnd.reg, index.reg), [], [loc, rnd, index], pure=False)
    for s in node.outputs:
        if s.is_linked and s.name not in ("Location", "Random"):
            c.unsupported(node, f"output '{s.name}'")
    return _outputs(node, Location=loc, Random=rnd)


RAY_OUTPUTS = {"Is Camera Ray": op.RAY_CAMERA, "Is Shadow Ray": op.RAY_SHADOW,
               "Is Diffuse Ray": op.RAY_DIFFUSE, "Is Glossy Ray": op.RAY_GLOSSY,
               "Is Singular Ray": op.RAY_SINGULAR, "Is Reflection Ray": op.RAY_REFLECTION,
               "Is Transmission Ray": op.RAY_TRANSMISSION,
               "Is Volume Scatter Ray": op.RAY_VOLUME_SCATTER}


def light_path(c, node, frame, ctx):
    out = {}
    for s in node.outputs:
        if not s.is_linked:
            continue
        flag = RAY_OUTPUTS.get(s.name)
        if flag is not None:
            out[s.identifier] = _input_op(c, op.IN_RAY, 1, flag)
        else:
            c.unsupported(node, f"output '{s.name}'")
    return out


def fresnel(c, node, frame, ctx):
    ior = c.input(node, "IOR", frame, ctx)
    n = _normal_input(c, node, frame, ctx)
    v = c.alloc(1)
    c.emit(op.FRESNEL, (v.reg, ior.reg, n.reg), [], [v], pure=False)
    return _outputs(node, Fac=v)


def layer_weight(c, node, frame, ctx):
    blend = c.input(node, "Blend", frame, ctx)
    n = _normal_input(c, node, frame, ctx)
    f, g = c.alloc(1), c.alloc(1)
    c.emit(op.LAYER_WEIGHT, (f.reg, g.reg, blend.reg, n.reg), [], [f, g], pure=False)
    return _outputs(node, Fresnel=f, Facing=g)


def value_node(c, node, frame, ctx):
    return {node.outputs[0].identifier: c.const(node.outputs[0].default_value)}


def rgb_node(c, node, frame, ctx):
    return {node.outputs[0].identifier: c.const(node.outputs[0].default_value[:3])}


# -- converters --
def math_node(c, node, frame, ctx):
    a, b, d = (c.input(node, i, frame, ctx) for i in range(3))
    r = c.out(1, [a, b, d])
    c.emit(op.MATH, (MATH_MODES.index(node.operation), r.reg, a.reg, b.reg, d.reg,
                     int(node.use_clamp)), [a, b, d], [r])
    return {node.outputs[0].identifier: r}


def vector_math(c, node, frame, ctx):
    a, b, d = (c.socket_value(node.inputs[i], frame, ctx) for i in range(3))
    s = c.input(node, "Scale", frame, ctx) if "Scale" in node.inputs else c.const(1.0)
    mode = node.operation
    if mode == "REFRACT":
        s = c.socket_value(node.inputs[3], frame, ctx)  # the Ior socket
    vec, val = c.out(3, [a, b, d, s]), c.out(1, [a, b, d, s])
    c.emit(op.VECTOR_MATH, (VECTOR_MATH_MODES.index(mode), vec.reg, val.reg, a.reg, b.reg,
                            d.reg, s.reg), [a, b, d, s], [vec, val])
    return _outputs(node, Vector=vec, Value=val)


def mix_node(c, node, frame, ctx):
    kind = node.data_type
    if kind == "FLOAT":
        f, a, b = (c.socket_value(node.inputs[i], frame, ctx) for i in (0, 2, 3))
        r = c.out(1, [f, a, b])
        c.emit(op.MIX_FLOAT, (r.reg, f.reg, a.reg, b.reg, int(node.clamp_factor)), [f, a, b], [r])
        return {node.outputs[0].identifier: r}
    if kind == "VECTOR":
        nonuniform = node.factor_mode == "NON_UNIFORM"
        f = c.socket_value(node.inputs[1 if nonuniform else 0], frame, ctx)
        a, b = (c.socket_value(node.inputs[i], frame, ctx) for i in (4, 5))
        r = c.out(3, [f, a, b])
        c.emit(op.MIX_VECTOR, (r.reg, f.reg, a.reg, b.reg, int(node.clamp_factor),
                               int(nonuniform)), [f, a, b], [r])
        return {node.outputs[1].identifier: r}
    if kind == "RGBA":
        f, a, b = (c.socket_value(node.inputs[i], frame, ctx) for i in (0, 6, 7))
        r = c.out(3, [f, a, b])
        c.emit(op.MIX_COLOR, (MIX_MODES.index(node.blend_type), r.reg, f.reg, a.reg, b.reg,
                              int(node.clamp_factor), int(node.clamp_result)), [f, a, b], [r])
        return {node.outputs[2].identifier: r}
    c.unsupported(node, f"data type {kind}")
    return {}


def mix_rgb(c, node, frame, ctx):
    f, a, b = (c.socket_value(node.inputs[i], frame, ctx) for i in range(3))
    r = c.out(3, [f, a, b])
    c.emit(op.MIX_COLOR, (MIX_MODES.index(node.blend_type), r.reg, f.reg, a.reg, b.reg, 1,
                          int(node.use_clamp)), [f, a, b], [r])
    return {node.outputs[0].identifier: r}


def map_range(c, node, frame, ctx):
    if node.data_type != "FLOAT":
        c.unsupported(node, "vector")
        return {}
    v = c.input(node, "Value", frame, ctx)
    block = c.alloc(5)
    parts = [c.socket_value(node.inputs[i], frame, ctx) for i in (1, 2, 3, 4, 5)]
    for i, p in enumerate(parts):
        c.place(block.reg + i, p)
    block = type(block)(block.reg, 5, all(p.const for p in parts))
    r = c.out(1, [v, block])
    mode = MAP_RANGE_MODES.index(node.interpolation_type) | (int(node.clamp) << 4)
    c.emit(op.MAP_RANGE, (mode, r.reg, v.reg, block.reg), [v, block], [r])
    return _outputs(node, Result=r)


def clamp_node(c, node, frame, ctx):
    v, lo, hi = (c.socket_value(node.inputs[i], frame, ctx) for i in range(3))
    r = c.out(1, [v, lo, hi])
    c.emit(op.CLAMP, (int(node.clamp_type == "RANGE"), r.reg, v.reg, lo.reg, hi.reg),
           [v, lo, hi], [r])
    return _outputs(node, Result=r)


def separate_color(c, node, frame, ctx):
    col = c.input(node, "Color", frame, ctx)
    mode = COLOR_MODES.index(node.mode) if hasattr(node, "mode") else 0
    if mode == 0:
        r = col
    else:
        r = c.out(3, [col])
        c.emit(op.SEPARATE_COLOR, (mode, r.reg, col.reg), [col], [r])
    V = type(r)
    return {node.outputs[i].identifier: V(r.reg + i, 1, r.const) for i in range(3)}


def separate_legacy(mode):
    def handler(c, node, frame, ctx):
        col = c.socket_value(node.inputs[0], frame, ctx)
        r = col
        if mode:
            r = c.out(3, [col])
            c.emit(op.SEPARATE_COLOR, (mode, r.reg, col.reg), [col], [r])
        V = type(r)
        return {node.outputs[i].identifier: V(r.reg + i, 1, r.const) for i in range(3)}
    return handler


def separate_xyz(c, node, frame, ctx):
    v = c.socket_value(node.inputs[0], frame, ctx)
    V = type(v)
    return {node.outputs[i].identifier: V(v.reg + i, 1, v.const) for i in range(3)}


def combine(mode_of):
    def handler(c, node, frame, ctx):
        x, y, z = (c.socket_value(node.inputs[i], frame, ctx) for i in range(3))
        mode = mode_of(node)
        r = c.out(3, [x, y, z])
        if mode == 0:
            c.emit(op.COPY3, (r.reg, x.reg, y.reg, z.reg), [x, y, z], [r])
        else:
            c.emit(op.COMBINE_COLOR, (mode, r.reg, x.reg, y.reg, z.reg), [x, y, z], [r])
        return {node.outputs[0].identifier: r}
    return handler


def invert(c, node, frame, ctx):
    f, col = c.input(node, "Fac", frame, ctx), c.input(node, "Color", frame, ctx)
    r = c.out(3, [f, col])
    c.emit(op.INVERT, (r.reg, f.reg, col.reg), [f, col], [r])
    return {node.outputs[0].identifier: r}


def rgb_to_bw(c, node, frame, ctx):
    col = c.socket_value(node.inputs[0], frame, ctx)
    r = c.out(1, [col])
    c.emit(op.RGB_TO_BW, (r.reg, col.reg), [col], [r])
    return {node.outputs[0].identifier: r}


def hue_sat(c, node, frame, ctx):
    h, s, v, f, col = (c.socket_value(node.inputs[i], frame, ctx) for i in range(5))
    r = c.out(3, [h, s, v, f, col])
    c.emit(op.HSV, (r.reg, h.reg, s.reg, v.reg, f.reg, col.reg), [h, s, v, f, col], [r])
    return {node.outputs[0].identifier: r}


def bright_contrast(c, node, frame, ctx):
    col, b, k = (c.socket_value(node.inputs[i], frame, ctx) for i in range(3))
    r = c.out(3, [col, b, k])
    c.emit(op.BRIGHT_CONTRAST, (r.reg, col.reg, b.reg, k.reg), [col, b, k], [r])
    return {node.outputs[0].identifier: r}


def gamma(c, node, frame, ctx):
    col, g = (c.socket_value(node.inputs[i], frame, ctx) for i in range(2))
    r = c.out(3, [col, g])
    c.emit(op.GAMMA, (r.reg, col.reg, g.reg), [col, g], [r])
    return {node.outputs[0].identifier: r}


def color_ramp(c, node, frame, ctx):
    ramp = node.color_ramp
    table = np.array([ramp.evaluate(i / (RAMP_SIZE - 1)) for i in range(RAMP_SIZE)], np.float64)
    offset = c.b.add_data(table)
    f = c.input(node, "Fac", frame, ctx)
    col, alpha = c.out(3, [f]), c.out(1, [f])
    c.emit(op.RAMP, (col.reg, alpha.reg, f.reg, offset, RAMP_SIZE,
                     int(ramp.interpolation != "CONSTANT")), [f], [col, alpha])
    return _outputs(node, Color=col, Alpha=alpha)


def mapping(c, node, frame, ctx):
    vec = c.input(node, "Vector", frame, ctx)
    kind = ("POINT", "TEXTURE", "VECTOR", "NORMAL").index(node.vector_type)
    loc = c.input(node, "Location", frame, ctx) if kind < 2 else c.const(np.zeros(3))
    rot = c.input(node, "Rotation", frame, ctx)
    scale = c.input(node, "Scale", frame, ctx)
    r = c.out(3, [vec, loc, rot, scale])
    c.emit(op.MAPPING, (kind, r.reg, vec.reg, loc.reg, rot.reg, scale.reg),
           [vec, loc, rot, scale], [r])
    return {node.outputs[0].identifier: r}


def normal_map(c, node, frame, ctx):
    color = c.input(node, "Color", frame, ctx)
    strength = c.input(node, "Strength", frame, ctx)
    space = ("TANGENT", "OBJECT", "WORLD", "BLENDER_OBJECT", "BLENDER_WORLD").index(node.space)
    channel = -1
    if space == 0:
        channel = c.b.attribute(f"tangent:{node.uv_map}")
    elif space in (1, 3):
        c.warn("Normal Map in object space is rendered as world space (the object's "
               "rotation is not applied)")
    c.b.needs.add(NEEDS_NORMAL)
    r = c.alloc(3)
    c.emit(op.NORMAL_MAP, (space, r.reg, color.reg, strength.reg, channel), [], [r], pure=False)
    return _outputs(node, Normal=r)


def bump(c, node, frame, ctx):
    if ctx:
        c.warn("a Bump node inside another Bump node's height is rendered without its own bump")
        return _outputs(node, Normal=_normal_input(c, node, frame, 0))
    c.b.needs.update({NEEDS_BUMP, NEEDS_NORMAL})
    strength = c.input(node, "Strength", frame, 0)
    distance = c.input(node, "Distance", frame, 0)
    if node.invert:
        d = c.out(1, [distance])
        c.emit(op.MATH, (2, d.reg, distance.reg, c.const(-1.0).reg, 0, 0), [distance], [d])
        distance = d
    if "Filter Width" in node.inputs and node.inputs["Filter Width"].is_linked:
        c.warn("the Bump node's Filter Width is not used (MDLC differentiates the height)")
    heights = [c.input(node, "Height", frame, k) for k in range(3)]
    n = _normal_input(c, node, frame, 0)
    r = c.alloc(3)
    c.emit(op.BUMP, (r.reg, strength.reg, distance.reg, heights[0].reg, heights[1].reg,
                     heights[2].reg, n.reg), [], [r], pure=False)
    return _outputs(node, Normal=r)


# -- textures --
def _texture_vector(c, node, frame, ctx, default):
    socket = node.inputs.get("Vector")
    return c.socket_value(socket, frame, ctx, default=lambda: default(c, ctx))


def image_texture(c, node, frame, ctx):
    vec = _texture_vector(c, node, frame, ctx, lambda c, ctx: uv_map(c, "", ctx))
    if node.projection != "FLAT":
        c.warn(f"Image Texture '{node.name}': {node.projection} projection is rendered as FLAT")
    image = node.image
    if image is not None and image.source == "TILED":
        c.warn(f"Image Texture '{node.name}': UDIM tiles are not supported; the first tile "
               "is repeated")
    if image is not None and image.source in ("MOVIE", "SEQUENCE", "VIEWER"):
        c.warn(f"Image Texture '{node.name}': {image.source.lower()} images render as their "
               "current frame")
    interp = {"Linear": op.INTERP_LINEAR, "Closest": op.INTERP_CLOSEST,
              "Cubic": op.INTERP_CUBIC, "Smart": op.INTERP_CUBIC}.get(node.interpolation,
                                                                      op.INTERP_LINEAR)
    ext = {"REPEAT": op.EXT_REPEAT, "EXTEND": op.EXT_EXTEND, "CLIP": op.EXT_CLIP,
           "MIRROR": op.EXT_MIRROR}.get(node.extension, op.EXT_REPEAT)
    flags = interp | ext << 2
    alpha_linked = node.outputs["Alpha"].is_linked
    if image is not None and not alpha_linked and image.alpha_mode not in ("CHANNEL_PACKED",
                                                                             "NONE"):
        flags |= op.IMAGE_PREMULTIPLY  # Cycles' colour output is associated alpha
    col, alpha = c.alloc(3), c.alloc(1)
    c.emit(op.TEX_IMAGE, (col.reg, alpha.reg, vec.reg, c.b.image(c.images(node)), flags), [],
           [col, alpha], pure=False)
    return _outputs(node, Color=col, Alpha=alpha)


def checker_texture(c, node, frame, ctx):
    vec = _texture_vector(c, node, frame, ctx, generated)
    c1, c2, s = (c.input(node, k, frame, ctx) for k in ("Color1", "Color2", "Scale"))
    col, fac = c.out(3, [vec, c1, c2, s]), c.out(1, [vec, c1, c2, s])
    c.emit(op.TEX_CHECKER, (col.reg, fac.reg, vec.reg, c1.reg, c2.reg, s.reg),
           [vec, c1, c2, s], [col, fac])
    return _outputs(node, Color=col, Fac=fac)


def gradient_texture(c, node, frame, ctx):
    vec = _texture_vector(c, node, frame, ctx, generated)
    col, fac = c.out(3, [vec]), c.out(1, [vec])
    c.emit(op.TEX_GRADIENT, (GRADIENT_MODES.index(node.gradient_type), col.reg, fac.reg,
                             vec.reg), [vec], [col, fac])
    return _outputs(node, Color=col, Fac=fac)


def magic_texture(c, node, frame, ctx):
    vec = _texture_vector(c, node, frame, ctx, generated)
    s, d = c.input(node, "Scale", frame, ctx), c.input(node, "Distortion", frame, ctx)
    col, fac = c.out(3, [vec, s, d]), c.out(1, [vec, s, d])
    c.emit(op.TEX_MAGIC, (node.turbulence_depth, col.reg, fac.reg, vec.reg, s.reg, d.reg),
           [vec, s, d], [col, fac])
    return _outputs(node, Color=col, Fac=fac)


VALUE_NODES = {
    "TEX_COORD": tex_coord, "UVMAP": uvmap_node, "NEW_GEOMETRY": geometry_node,
    "VERTEX_COLOR": color_attribute, "ATTRIBUTE": attribute_node, "OBJECT_INFO": object_info,
    "LIGHT_PATH": light_path, "FRESNEL": fresnel, "LAYER_WEIGHT": layer_weight,
    "VALUE": value_node, "RGB": rgb_node,
    "MATH": math_node, "VECT_MATH": vector_math, "MIX": mix_node, "MIX_RGB": mix_rgb,
    "MAP_RANGE": map_range, "CLAMP": clamp_node,
    "SEPARATE_COLOR": separate_color, "SEPRGB": separate_legacy(0),
    "SEPHSV": separate_legacy(1), "SEPXYZ": separate_xyz,
    "COMBINE_COLOR": combine(lambda n: COLOR_MODES.index(n.mode)),
    "COMBRGB": combine(lambda n: 0), "COMBHSV": combine(lambda n: 1),
    "COMBXYZ": combine(lambda n: 0),
    "INVERT": invert, "RGBTOBW": rgb_to_bw, "HUE_SAT": hue_sat,
    "BRIGHTCONTRAST": bright_contrast, "GAMMA": gamma, "VALTORGB": color_ramp,
    "MAPPING": mapping, "NORMAL_MAP": normal_map, "BUMP": bump,
    "TEX_IMAGE": image_texture, "TEX_CHECKER": checker_texture,
    "TEX_GRADIENT": gradient_texture, "TEX_MAGIC": magic_texture,
}


# -- shaders --
def _block(c, node, frame, names):
    """Copy socket values into a closure's register block: names is a
    list of (opcodes offset, socket name or a callable giving a Value)."""
    block = c.b.alloc(op.PRINCIPLED_SIZE)
    for offset, source in names:
        c.place(block + offset, source() if callable(source) else c.input(node, source, frame, 0))
    return block


def principled(c, node, frame, weight):
    def has(name):
        return name in node.inputs

    fields = [(op.P_BASE, "Base Color"), (op.P_METALLIC, "Metallic"),
              (op.P_ROUGHNESS, "Roughness"), (op.P_IOR, "IOR"), (op.P_ALPHA, "Alpha"),
              (op.P_NORMAL, lambda: _normal_input(c, node, frame, 0)),
              (op.P_SPECULAR_LEVEL, "Specular IOR Level"), (op.P_SPECULAR_TINT, "Specular Tint"),
              (op.P_EMISSION, "Emission Color"),
              (op.P_EMISSION_STRENGTH, "Emission Strength"), (op.P_COAT_WEIGHT, "Coat Weight"),
              (op.P_COAT_ROUGHNESS, "Coat Roughness"), (op.P_COAT_IOR, "Coat IOR"),
              (op.P_COAT_TINT, "Coat Tint")]
    fields = [(o, s) for o, s in fields if callable(s) or has(s)]
    block = _block(c, node, frame, fields)
    c.emit(op.CLOSURE_PRINCIPLED, (weight.reg, block), [], [], pure=False)
    _principled_notes(c, node)
    em = node.inputs.get("Emission Strength")
    col = node.inputs.get("Emission Color")
    if em is not None and (em.is_linked or em.default_value != 0.0) and (
            col.is_linked or any(col.default_value[:3])):
        c.b.emissive = True
    alpha = node.inputs.get("Alpha")
    if alpha is not None and (alpha.is_linked or alpha.default_value < 1.0):
        c.b.transparent = True


def _linked_or(node, name, test):
    s = node.inputs.get(name)
    return s is not None and (s.is_linked or test(s.default_value))


def _principled_notes(c, node):
    if _linked_or(node, "Subsurface Weight", lambda v: v > 0):
        c.warn("subsurface scattering is rendered as diffuse reflection of the base colour")
    if _linked_or(node, "Sheen Weight", lambda v: v > 0):
        c.warn("sheen is not rendered yet")
    if _linked_or(node, "Anisotropic", lambda v: v > 0):
        c.warn("anisotropic specular is rendered as isotropic")
    if node.inputs.get("Coat Normal") is not None and node.inputs["Coat Normal"].is_linked:
        c.warn("the coat's own normal is not used (the coat uses the base normal)")
    if _linked_or(node, "Coat Weight", lambda v: v > 0):
        c.warn("the coat is rendered in the one GGX lobe, its roughness averaged with the "
               "base's by weight")


def diffuse(c, node, frame, weight):
    col = c.input(node, "Color", frame, 0)
    n = _normal_input(c, node, frame, 0)
    if _linked_or(node, "Roughness", lambda v: v > 0):
        c.warn("Diffuse BSDF roughness (Oren-Nayar) is rendered as Lambert")
    c.emit(op.CLOSURE_DIFFUSE, (weight.reg, col.reg, n.reg), [], [], pure=False)


def glossy(c, node, frame, weight):
    col = c.input(node, "Color", frame, 0)
    rough = c.input(node, "Roughness", frame, 0)
    n = _normal_input(c, node, frame, 0)
    c.emit(op.CLOSURE_GLOSSY, (weight.reg, col.reg, rough.reg, n.reg), [], [], pure=False)


def emission(c, node, frame, weight):
    col = c.input(node, "Color", frame, 0)
    s = c.input(node, "Strength", frame, 0)
    c.emit(op.CLOSURE_EMISSION, (weight.reg, col.reg, s.reg), [], [], pure=False)
    if not (s.const and c.values(s)[0] == 0.0):
        c.b.emissive = True


def transparent(c, node, frame, weight):
    col = c.input(node, "Color", frame, 0)
    c.emit(op.CLOSURE_TRANSPARENT, (weight.reg, col.reg), [], [], pure=False)
    c.b.transparent = True


def holdout(c, node, frame, weight):
    c.emit(op.CLOSURE_HOLDOUT, (weight.reg,), [], [], pure=False)


def glass(c, node, frame, weight):
    col = c.input(node, "Color", frame, 0)
    rough = c.input(node, "Roughness", frame, 0)
    ior = c.input(node, "IOR", frame, 0)
    n = _normal_input(c, node, frame, 0)
    if not rough.const or c.values(rough)[0] >= 0.05:
        c.warn(f"rough {node.bl_label} is not rendered yet (only roughness under 0.05)")
    c.emit(op.CLOSURE_GLASS, (weight.reg, col.reg, rough.reg, ior.reg, n.reg,
                              int(node.type == "BSDF_REFRACTION")), [], [], pure=False)


def translucent(c, node, frame, weight):
    col = c.input(node, "Color", frame, 0)
    n = _normal_input(c, node, frame, 0)
    c.warn("Translucent BSDF is not rendered yet (no transmission through rough surfaces)")
    c.emit(op.CLOSURE_TRANSLUCENT, (weight.reg, col.reg, n.reg), [], [], pure=False)


def mix_shader(c, node, frame, weight):
    fac = c.socket_value(node.inputs[0], frame, 0)
    c.closure(node.inputs[1], frame, c.scale(weight, fac, inverse=True))
    c.closure(node.inputs[2], frame, c.scale(weight, fac))


def add_shader(c, node, frame, weight):
    c.closure(node.inputs[0], frame, weight)
    c.closure(node.inputs[1], frame, weight)


SHADER_NODES = {
    "BSDF_PRINCIPLED": principled, "BSDF_DIFFUSE": diffuse, "BSDF_GLOSSY": glossy,
    "BSDF_ANISOTROPIC": glossy, "EMISSION": emission, "BSDF_TRANSPARENT": transparent,
    "HOLDOUT": holdout, "BSDF_GLASS": glass, "BSDF_REFRACTION": glass,
    "BSDF_TRANSLUCENT": translucent, "MIX_SHADER": mix_shader, "ADD_SHADER": add_shader,
}
