"""The shader programs' instruction set (shared by the add-on's compiler
and the core's interpreter, kernel.py).

An instruction is WIDTH int32: [opcode, a1, ..., a7]. Arguments are
register indices (float64 registers; a vector or colour is 3 consecutive
registers), mode numbers, or indices into the program table's data and
image arrays. The register image of a program (ShaderProgram.registers)
holds every constant, so unlinked sockets and folded values cost nothing.

Bump contexts: an input instruction's `ctx` argument is 0 for the shading
point itself and 1 or 2 for the points offset by the bump differentials
dPdx and dPdy (the Bump node evaluates its height three times, as Cycles).
"""
WIDTH = 8

# Inputs: [op, out, ctx, ...]
IN_POSITION = 1      # out(3) world position, metres
IN_NORMAL = 2        # out(3) shading normal (facing the viewer)
IN_GNORMAL = 3       # out(3) geometric normal (facing the viewer)
IN_INCOMING = 4      # out(3) unit direction towards the viewer (Cycles' I)
IN_BACKFACING = 5    # out 1.0 on a back face
IN_ATTR = 6          # out(width), ctx, channel, width: a mesh attribute
IN_OBJECT = 7        # out(3), ctx: object-space position
IN_GENERATED = 8     # out(3), ctx: the mesh's texture-space position
IN_OBJECT_INFO = 9   # out(3) location, out2 random, out3 index: [op, loc, random, index]
IN_RAY = 10          # out, flag: 1.0 when the batch's ray kind has the flag (RAY_*)

# Converters: [op, mode, out, a, b, c, ...]
MATH = 20            # mode, out, a, b, c, clamp
VECTOR_MATH = 21     # mode, out_vector, out_value, a, b, c, scale
MIX_FLOAT = 22       # out, fac, a, b, clamp_factor
MIX_VECTOR = 23      # out, fac, a, b, clamp_factor, non_uniform
MIX_COLOR = 24       # mode, out, fac, a, b, clamp_factor, clamp_result
COPY3 = 25           # out(3), x, y, z (Combine XYZ, Combine Color RGB)
SEPARATE_COLOR = 26  # mode, out(3), color (HSV, HSL; RGB is registers alone)
COMBINE_COLOR = 27   # mode, out(3), x, y, z
INVERT = 28          # out, fac, color
RGB_TO_BW = 29       # out, color
HSV = 30             # out, hue, saturation, value, fac, color
BRIGHT_CONTRAST = 31 # out, color, bright, contrast
GAMMA = 32           # out, color, gamma
MAP_RANGE = 33       # mode | clamp << 4, out, value, block (from_min, from_max, to_min, to_max, steps)
CLAMP = 34           # mode, out, value, min, max
RAMP = 35            # out_color, out_alpha, fac, data offset, size, interpolate
MAPPING = 38         # mode, out, vector, location, rotation, scale
FRESNEL = 43         # out, ior, normal
LAYER_WEIGHT = 44    # out_fresnel, out_facing, blend, normal
NORMAL_MAP = 45      # space, out, color, strength, channel (tangent xyz + sign)
BUMP = 46            # out, strength, distance | invert sign, h_c, h_x, h_y, normal
MOVE = 48            # out, source, width

# Textures
TEX_IMAGE = 60       # out_color, out_alpha, vector, image, flags
TEX_CHECKER = 61     # out_color, out_fac, vector, color1, color2, scale
TEX_GRADIENT = 62    # mode, out_color, out_fac, vector
TEX_MAGIC = 64       # depth, out_color, out_fac, vector, scale, distortion

# Closures: [op, weight, block] with the block's registers in a fixed order
CLOSURE_PRINCIPLED = 80  # weight, block (PRINCIPLED_* offsets)
CLOSURE_DIFFUSE = 81     # weight, color, normal
CLOSURE_EMISSION = 82    # weight, color, strength
CLOSURE_TRANSPARENT = 83 # weight, color
CLOSURE_HOLDOUT = 84     # weight
CLOSURE_GLOSSY = 85      # weight, color, roughness, normal
CLOSURE_TRANSLUCENT = 86 # weight, color, normal
CLOSURE_GLASS = 87       # weight, color, roughness, ior, normal, mode (0 glass, 1 refraction)

# The Principled block: register offsets from its start.
P_BASE = 0            # (3)
P_METALLIC = 3
P_ROUGHNESS = 4
P_IOR = 5
P_ALPHA = 6
P_NORMAL = 7          # (3)
P_SPECULAR_LEVEL = 10
P_SPECULAR_TINT = 11  # (3)
P_EMISSION = 14       # (3)
P_EMISSION_STRENGTH = 17
P_COAT_WEIGHT = 18
P_COAT_ROUGHNESS = 19
P_COAT_IOR = 20
P_COAT_TINT = 21      # (3)
PRINCIPLED_SIZE = 24

# Ray kinds (IN_RAY): Light Path's flags, per evaluated batch.
RAY_CAMERA = 1
RAY_SHADOW = 2
RAY_DIFFUSE = 4
RAY_GLOSSY = 8
RAY_SINGULAR = 16
RAY_REFLECTION = 32
RAY_TRANSMISSION = 64
RAY_VOLUME_SCATTER = 128

# Image flags (TEX_IMAGE): interpolation | extension << 2 | IMAGE_PREMULTIPLY
INTERP_LINEAR, INTERP_CLOSEST, INTERP_CUBIC = 0, 1, 2
EXT_REPEAT, EXT_EXTEND, EXT_CLIP, EXT_MIRROR = 0, 1, 2, 3
IMAGE_PREMULTIPLY = 64

# The kernel's output columns per point (closure sums, kernel.py).
OUT_DIFFUSE = 0       # (3) diffuse reflectance (Lambert), closure-weighted
OUT_F0 = 3            # (3) the GGX lobe's F0 term weight
OUT_WHITE = 6         # the GGX lobe's white (Schlick) term weight
OUT_ALPHA = 7         # sum of specular weight x GGX alpha
OUT_SPEC_WEIGHT = 8   # sum of specular weights (alpha = OUT_ALPHA / this)
OUT_EMISSION = 9      # (3) emitted radiance, W m^-2 sr^-1
OUT_TRANSPARENT = 12  # (3) transparency: what passes straight through
OUT_HOLDOUT = 15
OUT_NORMAL = 16       # (3) closure-weighted shading normal (normalised after)
OUT_BASE = 19         # (3) base colour of mirrors and glass (their tint)
OUT_GLOSSY = 22       # (3) the glossy lobe's directional albedo (Glossy Color pass)
OUT_SIZE = 25
