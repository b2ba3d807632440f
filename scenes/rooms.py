"""Two closed rooms lit only through a window, where indirect light
dominates (the seed's Kitchen case): built in the current Blender session
on a factory scene whose cube and light they remove.

  sun_room   6 x 4 x 3 m, a 1.6 x 1.2 m window in the +Y wall, the sun
             (strength 10, 0.5 degrees) shining through it onto the floor;
             a table and a cupboard; every surface diffuse.
  sky_room   the same room with a 2.4 x 1.6 m window, lit by an
             environment map (forest.exr from Blender's studio lights,
             strength 3) and nothing else; its floor glossy (Principled,
             roughness 0.3, specular 0.5), the rest diffuse.

    import rooms; scene = rooms.sun_room(bpy.context.scene)

Walls are 0.2 m thick boxes, so the window has reveals and the room
leaks no light at its corners."""
import math
import os

import bpy


def _material(name, rgb, roughness=1.0, specular=0.0):
    """A Principled BSDF material: diffuse unless `specular` (IOR level)."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (*rgb, 1.0)
    bsdf.inputs["Roughness"].default_value = roughness
    bsdf.inputs["Specular IOR Level"].default_value = specular
    return mat


def _box(scene, name, lo, hi, material):
    """An axis-aligned box from corner lo to corner hi (metres)."""
    mesh = bpy.data.meshes.new(name)
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    verts = [(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    mesh.from_pydata(verts, [], faces)
    mesh.materials.append(material)
    ob = bpy.data.objects.new(name, mesh)
    scene.collection.objects.link(ob)
    return ob


def _room(scene, window_x, window_z, floor_material):
    """The room's walls around a window spanning window_x and window_z
    (metres) in the +Y wall, its floor, furniture and camera."""
    for name in ("Cube", "Light"):
        if name in bpy.data.objects:
            bpy.data.objects.remove(bpy.data.objects[name])
    wall = _material("Wall", (0.7, 0.7, 0.68))
    wood = _material("Wood", (0.45, 0.3, 0.2))
    t = 0.2
    (wx0, wx1), (wz0, wz1) = window_x, window_z
    boxes = [("Floor", (-3 - t, -2 - t, -t), (3 + t, 2 + t, 0), floor_material),
             ("Ceiling", (-3 - t, -2 - t, 3), (3 + t, 2 + t, 3 + t), wall),
             ("WallW", (-3 - t, -2, 0), (-3, 2, 3), wall),
             ("WallE", (3, -2, 0), (3 + t, 2, 3), wall),
             ("WallS", (-3, -2 - t, 0), (3, -2, 3), wall),
             ("WallN_left", (-3, 2, 0), (wx0, 2 + t, 3), wall),
             ("WallN_right", (wx1, 2, 0), (3, 2 + t, 3), wall),
             ("WallN_below", (wx0, 2, 0), (wx1, 2 + t, wz0), wall),
             ("WallN_above", (wx0, 2, wz1), (wx1, 2 + t, 3), wall),
             ("Table", (-2.4, -1.2, 0), (-1.2, -0.2, 0.75), wood),
             ("Cupboard", (1.8, -1.9, 0), (2.9, -1.3, 1.8), wood)]
    for name, lo, hi, mat in boxes:
        _box(scene, name, lo, hi, mat)
    cam = scene.camera
    cam.location = (-2.6, -1.7, 1.6)
    cam.rotation_euler = (math.radians(72), 0.0, math.radians(-40))
    cam.data.lens = 16.0
    return scene


def _black_world(scene):
    world = scene.world
    world.use_nodes = True
    background = next(n for n in world.node_tree.nodes if n.type == "BACKGROUND")
    background.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    background.inputs["Strength"].default_value = 0.0


def sun_room(scene):
    """The sun-lit room (module docstring)."""
    _black_world(scene)
    _room(scene, (-0.8, 0.8), (1.0, 2.2), _material("Floor", (0.5, 0.4, 0.3)))
    sun = bpy.data.lights.new("Sun", "SUN")
    sun.energy = 10.0
    sun.angle = math.radians(0.5)
    ob = bpy.data.objects.new("Sun", sun)
    scene.collection.objects.link(ob)
    ob.rotation_euler = (math.radians(-50), 0.0, math.radians(10))  # along -Y and down
    return scene


def sky_room(scene):
    """The sky-lit room with the glossy floor (module docstring)."""
    _room(scene, (-1.2, 1.2), (0.8, 2.4),
          _material("Floor", (0.5, 0.4, 0.3), roughness=0.3, specular=0.5))
    world = scene.world
    world.use_nodes = True
    tree = world.node_tree
    folder = bpy.utils.system_resource("DATAFILES", path="studiolights/world")
    env = tree.nodes.new("ShaderNodeTexEnvironment")
    env.image = bpy.data.images.load(os.path.join(folder, "forest.exr"), check_existing=True)
    background = next(n for n in tree.nodes if n.type == "BACKGROUND")
    background.inputs["Strength"].default_value = 3.0
    tree.links.new(env.outputs["Color"], background.inputs["Color"])
    return scene
