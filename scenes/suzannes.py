"""Five Suzannes on a grey floor under one point light: smooth-shaded
coarse meshes lit at grazing angles, where shadow rays leave facets that
face away from the light (Cycles' shadow-terminator offset) and flat quads
that are not planar (each triangle shaded with its own normal). Direct
light only, black world. Built in the current Blender session:

    import suzannes; scene = suzannes.build(bpy.context.scene)
"""
import math

import bpy


def _diffuse(name, color):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    return mat


def build(scene, smooth=True, light_radius=0.1, resolution=(160, 120)):
    """Replace the factory scene's cube with the floor and five Suzannes
    (smooth or flat shaded), place its light (3000 W point light of radius
    `light_radius`, 6 m up and 3 m in front) and camera."""
    for name in ("Cube",):
        if name in bpy.data.objects:
            bpy.data.objects.remove(bpy.data.objects[name])
    bpy.ops.mesh.primitive_plane_add(size=30, location=(0, 0, 0))
    bpy.context.object.data.materials.append(_diffuse("Floor", (0.5, 0.5, 0.5)))
    skin = _diffuse("Suzanne", (0.8, 0.5, 0.3))
    for i in range(5):
        bpy.ops.mesh.primitive_monkey_add(location=(-4.0 + 2.0 * i, 0, 1.0))
        if smooth:
            bpy.ops.object.shade_smooth()
        else:
            bpy.ops.object.shade_flat()
        bpy.context.object.data.materials.append(skin)
    light = bpy.data.objects["Light"]
    light.data.type = "POINT"
    light.data.energy = 3000.0
    light.data.shadow_soft_size = light_radius
    light.location = (0, -3, 6)
    scene.camera.location = (0, -12, 4)
    scene.camera.rotation_euler = (math.radians(75), 0, 0)
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    return scene
