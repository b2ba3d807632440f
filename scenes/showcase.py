"""Builds scenes/showcase.blend: diffuse objects on a floor lit by one light
of each Blender type (point, spot, rectangle and disk area lights, sun), an
image-textured panel, a black world. The bundled scene of the README's
render command and of the light-type tests.

    python scenes/showcase.py                      # rewrite scenes/showcase.blend (bpy)
    blender -b --python scenes/showcase.py -- OUT.blend [W H]   # in any Blender 4.2+

It builds into the current scene, emptied of its objects, and leaves the
user's preferences and installed extensions alone (no factory reset).
"""
import math
import os
import sys

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
CHECKER = os.path.join(HERE, "textures", "checker.png")


def _diffuse(name, color):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    bsdf.inputs["Roughness"].default_value = 1.0
    return mat


def _textured(name, image_path):
    mat = _diffuse(name, (1, 1, 1))
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = bpy.data.images.load(image_path, check_existing=True)
    links.new(tex.outputs["Color"], nodes["Principled BSDF"].inputs["Base Color"])
    return mat


def write_checker(path=CHECKER, size=64, squares=8):
    """An sRGB 8-bit checker PNG (orange and pale blue)."""
    if os.path.exists(path):
        return path
    os.makedirs(os.path.dirname(path), exist_ok=True)
    img = bpy.data.images.new("checker_gen", size, size)
    yy, xx = np.mgrid[0:size, 0:size] * squares // size
    odd = ((xx + yy) % 2).astype(bool)
    px = np.where(odd[..., None], [0.9, 0.45, 0.1, 1.0], [0.55, 0.75, 0.9, 1.0])
    img.pixels.foreach_set(px.astype(np.float32).ravel())
    img.filepath_raw = path
    img.file_format = "PNG"
    img.save()
    bpy.data.images.remove(img)
    return path


def _light(name, kind, location, rotation, energy, color=(1, 1, 1), **props):
    data = bpy.data.lights.new(name, kind)
    data.energy = energy
    data.color = color
    for k, v in props.items():
        setattr(data, k, v)
    ob = bpy.data.objects.new(name, data)
    ob.location = location
    ob.rotation_euler = rotation
    bpy.context.scene.collection.objects.link(ob)
    return ob


def build(resolution=(320, 180)):
    """Build the showcase into the current scene after removing its objects;
    returns the scene."""
    scene = bpy.context.scene
    for ob in list(scene.objects):
        bpy.data.objects.remove(ob)
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    world = bpy.data.worlds.new("World")
    world.color = (0, 0, 0)
    if world.node_tree is not None:
        for node in world.node_tree.nodes:
            if node.type == "BACKGROUND":
                node.inputs["Strength"].default_value = 0.0
    scene.world = world
    if hasattr(scene, "mdlc"):  # the exact method: modest settings keep it quick
        scene.mdlc.eye_samples = 16
        scene.mdlc.area_light_samples = 16
        scene.mdlc.sphere_light_samples = 8
        scene.mdlc.sun_samples = 8

    bpy.ops.mesh.primitive_plane_add(size=20)
    bpy.context.object.name = "Floor"
    bpy.context.object.data.materials.append(_diffuse("Floor", (0.8, 0.8, 0.8)))
    bpy.ops.mesh.primitive_plane_add(size=20, location=(0, 6, 5), rotation=(math.pi / 2, 0, 0))
    bpy.context.object.name = "Wall"
    bpy.context.object.data.materials.append(_diffuse("Wall", (0.6, 0.62, 0.7)))

    bpy.ops.mesh.primitive_monkey_add(location=(0, 0, 1.0), rotation=(0.3, 0, 0))
    monkey = bpy.context.object
    monkey.name = "Suzanne"
    bpy.ops.object.shade_smooth()
    mod = monkey.modifiers.new("Subdivision", "SUBSURF")
    mod.levels = mod.render_levels = 2
    monkey.data.materials.append(_diffuse("Suzanne", (0.8, 0.35, 0.25)))

    bpy.ops.mesh.primitive_cube_add(size=1.2, location=(-2.6, 0.8, 0.6), rotation=(0, 0, 0.4))
    bpy.context.object.name = "Cube"
    bpy.context.object.data.materials.append(_diffuse("Cube", (0.25, 0.6, 0.3)))
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.7, location=(2.6, 0.6, 0.7))
    bpy.context.object.name = "Sphere"
    bpy.ops.object.shade_smooth()
    bpy.context.object.data.materials.append(_diffuse("Sphere", (0.3, 0.4, 0.85)))
    bpy.ops.mesh.primitive_plane_add(size=2.0, location=(0, 4.5, 1.6), rotation=(math.pi / 2, 0, 0))
    bpy.context.object.name = "Panel"
    bpy.context.object.data.materials.append(_textured("Checker", write_checker()))

    _light("Point", "POINT", (-2.0, -2.0, 3.0), (0, 0, 0), 300.0, (1.0, 0.85, 0.7),
           shadow_soft_size=0.1)
    _light("Spot", "SPOT", (3.5, -3.0, 5.0), (0.6, 0, 0.75), 1200.0, (0.7, 0.8, 1.0),
           spot_size=math.radians(40), spot_blend=0.3, shadow_soft_size=0.05)
    _light("AreaRect", "AREA", (0, -1.5, 4.0), (0.35, 0, 0), 250.0, shape="RECTANGLE",
           size=2.0, size_y=0.6)
    _light("AreaDisk", "AREA", (-4.0, 2.5, 2.5), (0, -1.1, 0), 150.0, (1.0, 0.6, 0.4),
           shape="DISK", size=1.0)
    _light("Sun", "SUN", (0, 0, 10), (0.9, 0.2, 2.4), 0.6, angle=math.radians(3.0))

    cam_data = bpy.data.cameras.new("Camera")
    cam_data.lens = 32
    cam = bpy.data.objects.new("Camera", cam_data)
    cam.location = (0.0, -9.0, 3.2)
    cam.rotation_euler = (math.radians(76), 0, 0)
    scene.collection.objects.link(cam)
    scene.camera = cam
    for flag in ("use_pass_z", "use_pass_normal", "use_pass_diffuse_color"):
        setattr(scene.view_layers[0], flag, True)
    return scene


if __name__ == "__main__":
    if not hasattr(bpy.types.Scene, "mdlc"):  # not installed: register the checkout's
        sys.path.insert(0, os.path.dirname(HERE))
        import addon
        addon.register()
    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    build(tuple(int(a) for a in args[1:3]) if len(args) >= 3 else (320, 180))
    out = os.path.abspath(args[0]) if args else os.path.join(HERE, "showcase.blend")
    bpy.ops.file.make_paths_relative()
    bpy.ops.wm.save_as_mainfile(filepath=out, compress=True)
    print("wrote", out)
    sys.exit(0)
