"""Depsgraph object instances -> meshes, instances and lights of one Scene.

Each evaluated mesh is exported once, however many instances use it
(keyed by the evaluated data's pointer); the per-instance loop only copies
the transform (4x4, object to world, metres). Render-disabled objects never reach
the render depsgraph; camera/shadow ray visibility and holdout are kept per
instance.
"""
import time

import numpy as np
from mdlc_core.scene import Instance, Material, Scene, Texture
from mdlc_core.volume.media import grid_box, is_closed

from . import compat, motion
from .camera import border_region, export_camera, export_depth_of_field, render_size
from .light import export_light
from .material import MaterialExporter, image_pixels, needs_tangents
from .mesh import export_mesh
from .report import ExportError, Report
from .volume import export_medium
from .volume_object import export_fluid_domain, export_volume_object, fluid_domain

GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}


class MeshCache:
    """Each evaluated mesh exported once (keyed by the evaluated data's
    pointer, or by object for curves, text and metaballs), kept between
    exports of one scene: `forget` drops what an edited object produced,
    and a mesh read again that equals the one it replaces keeps its index
    (Blender also reports geometry updates that change nothing, such as a
    material edit in 5.3). Warnings of a mesh are replayed whenever an
    export uses it."""

    def __init__(self):
        self.meshes = []  # mdlc_core Mesh, indexed by the cache's indices
        self.index = {}  # key -> index into meshes, -1 without triangles
        self.keys_of = {}  # original object pointer -> its keys
        self.previous = {}  # original object pointer -> indices `forget` dropped
        self.warnings = {}  # index -> warnings of that mesh
        self.exported = 0  # meshes converted so far (for tests and statistics)
        self.changed = 0  # of those, meshes that differ from any they replace

    def get(self, ob, report) -> int:
        """Index of the object's evaluated mesh in `meshes` (exported on
        first use), or -1 without triangles."""
        owner = ob.original.as_pointer()
        tangents = needs_tangents(ob)
        if ob.type == "MESH":
            key = (ob.data.as_pointer(), tangents)
            if key not in self.index:
                self.index[key] = self._add(export_mesh(ob.data, ob.data.name, tangents, report),
                                            ob.name, owner)
        else:
            key = ("to_mesh", owner, _data_pointer(ob), tangents)
            if key not in self.index:
                me = ob.to_mesh()
                try:
                    self.index[key] = self._add(
                        export_mesh(me, ob.name, tangents, report) if me else None,
                        ob.name, owner)
                finally:
                    ob.to_mesh_clear()
        self.keys_of.setdefault(owner, set()).add(key)
        index = self.index[key]
        for message in self.warnings.get(index, ()):
            report.warn(message)
        return index

    def forget(self, objects):
        """Drop the meshes of these original objects (pointers), whose
        geometry may have changed: they are read again when next used, and
        kept where they turn out the same; others stay in `meshes`
        unreferenced."""
        self.previous = {}
        for ob in objects:
            for key in self.keys_of.pop(ob, ()):
                index = self.index.pop(key, None)
                if index is not None and index >= 0:
                    self.previous.setdefault(ob, []).append(index)

    def _add(self, mesh, name, owner) -> int:
        self.exported += 1
        if mesh is None or mesh.triangle_count == 0:
            return -1
        for index in self.previous.get(owner, ()):
            if _same_mesh(mesh, self.meshes[index]):
                return index
        self.changed += 1
        self.meshes.append(mesh)
        index = len(self.meshes) - 1
        bad = ~np.isfinite(mesh.positions).all(axis=1)
        if bad.any():
            self.warnings[index] = [f"Object '{name}': {int(bad.sum())} vertices have NaN or "
                                    "infinite coordinates; their triangles are skipped"]
        return index


def _same_mesh(a, b) -> bool:
    """The same triangles, vertices, normals, slots and UVs."""
    if (a.uvs is None) != (b.uvs is None) or a.attributes.keys() != b.attributes.keys():
        return False
    if not all(np.array_equal(a.attributes[k], b.attributes[k]) for k in a.attributes):
        return False
    return all(np.array_equal(x, y) for x, y in (
        (a.positions, b.positions), (a.triangles, b.triangles),
        (a.corner_normals, b.corner_normals), (a.material_slots, b.material_slots),
        (a.uvs if a.uvs is not None else 0, b.uvs if b.uvs is not None else 0)))


class ExportCache:
    """What one scene's exports share (viewport updates, persistent data):
    meshes, materials and images, and the world. A fresh one exports
    everything."""

    def __init__(self):
        self.meshes = MeshCache()
        self.materials = MaterialExporter()
        self.world = None  # (colour, texture, medium, warnings) of the last world export
        self.world_exports = 0


def _data_pointer(ob) -> int:
    return ob.data.as_pointer() if ob.data is not None else 0


def _slot_materials(ob, materials, mesh_index: int):
    """(S,) int32 global material ids of the object's slots ([-1] without
    slots); None for objects without triangles, whose materials are not
    exported."""
    if mesh_index < 0:
        return None
    return np.array([materials.material_id(s.material) for s in ob.material_slots] or [-1],
                    np.int32)


def motion_blur(bscene, view_layer) -> bool:
    """Render > Motion Blur and the view layer's switch (Cycles needs both)."""
    return bool(bscene.render.use_motion_blur and getattr(view_layer, "use_motion_blur", True))


def export_scene(depsgraph, timings: dict | None = None, engine=None,
                 cache: ExportCache | None = None, camera=None):
    """Returns (Scene, region, Report). Raises ExportError for scenes that
    cannot be rendered. With an engine and motion blur switched on, the
    scene is exported at the shutter's middle and what moves gets its
    transforms over the shutter (export/motion.py); the frame is restored
    afterwards, whatever happens. cache: an ExportCache whose meshes,
    materials and world are reused (not with motion blur, whose keys read
    other times); camera: a Camera to render instead of the scene's (the
    viewport's view), with the whole frame as region."""
    bscene = depsgraph.scene
    if engine is None or camera is not None or not motion_blur(bscene, depsgraph.view_layer):
        return _export(depsgraph, timings, None, cache or ExportCache(), camera)
    frame, subframe = bscene.frame_current, bscene.frame_subframe
    try:
        position = compat.motion_blur_position(bscene)
        if position != "CENTER":
            engine.frame_set(*motion.key_frame(frame, subframe,
                                               bscene.render.motion_blur_shutter, position, 0.0))
        return _export(depsgraph, timings, (engine, frame, subframe), ExportCache(), None)
    finally:
        engine.frame_set(frame, subframe)


def _export(depsgraph, timings, blur, cache: ExportCache, view_camera):
    """export_scene at the depsgraph's current time; blur: (engine, frame,
    subframe) to sample motion over that frame's shutter, or None."""
    t0 = time.perf_counter()
    bscene = depsgraph.scene
    report = Report()
    if view_camera is None:
        width, height = render_size(bscene)
        camera = export_camera(bscene, bscene.camera, width, height)
        # Evaluated camera transform (animation, constraints, parenting).
        cam_eval = bscene.camera.evaluated_get(depsgraph)
        camera.matrix = np.array(cam_eval.matrix_world, np.float64)
        export_depth_of_field(camera, cam_eval, depsgraph, report)
        region = border_region(bscene, width, height)
    else:
        camera = view_camera
        region = (0, 0, camera.width, camera.height)
    scene = Scene(camera=camera, film_transparent=bool(bscene.render.film_transparent),
                  light_groups=[g.name for g in depsgraph.view_layer.lightgroups],
                  world_lightgroup=bscene.world.lightgroup if bscene.world else "")
    meshes, materials = cache.meshes, cache.materials
    materials.begin(report)
    # Per (original object, evaluated data): mesh index, material ids and
    # flags, looked up once. Instances (duplis) of different objects can
    # share one temporary object, so inst.object's own address is no key.
    shared = {}
    shading_offset = []  # objects with a shadow-terminator shading offset
    motion_keys, motion_steps, motion_deform = [], [], []  # per scene.instances, when blurred
    deforming = []  # objects whose deformation motion blur is not rendered (not meshes)
    grid_media = []  # the media of Volume objects
    t_mesh = 0.0
    for inst in depsgraph.object_instances:
        ob = inst.object
        kind = ob.type
        if kind == "MESH" and fluid_domain(ob) is not None:
            medium = export_fluid_domain(ob, inst.matrix_world, materials, report)
            if medium is not None:
                grid_media.append(medium)
        elif kind in GEOMETRY_TYPES:
            key = (ob.original.as_pointer(), _data_pointer(ob))
            info = shared.get(key)
            if info is None:
                tm = time.perf_counter()
                mesh_index = meshes.get(ob, report)
                t_mesh += time.perf_counter() - tm
                deform = (blur is not None and mesh_index >= 0
                          and compat.object_motion(ob.original)[1]
                          and ob.original.is_deform_modified(bscene, "RENDER"))
                if deform and ob.type != "MESH":
                    deforming.append(ob.name)
                    deform = False
                terminator, shading = compat.shadow_terminator(ob)
                if shading > 0:
                    shading_offset.append(ob.name)
                info = shared[key] = (mesh_index, _slot_materials(ob, materials, mesh_index),
                                      ob.name, bool(ob.visible_camera),
                                      bool(ob.visible_shadow), bool(ob.is_holdout),
                                      terminator, deform, ob.lightgroup)
            if info[0] < 0:
                continue
            (mesh_index, slots, name, camera_ray, shadow_ray, holdout, terminator, deform,
             group) = info
            scene.instances.append(Instance(
                mesh=mesh_index, matrix=np.array(inst.matrix_world, np.float64),
                materials=slots, name=name, visible_camera=camera_ray,
                visible_shadow=shadow_ray, holdout=holdout, shadow_terminator=terminator,
                lightgroup=group))
            if blur is not None:
                motion_keys.append(motion.instance_key(inst))
                motion_steps.append(motion.instance_steps(inst, compat))
                motion_deform.append(deform)
        elif kind == "LIGHT":
            light = export_light(ob, inst.matrix_world, report)
            if light is not None:
                scene.lights.append(light)
        elif kind == "VOLUME":
            medium = export_volume_object(ob, inst.matrix_world, materials, report)
            if medium is not None:
                grid_media.append(medium)
    t1 = time.perf_counter()
    if shading_offset:
        report.warn(f"Shadow Terminator > Shading Offset is not rendered by MDLC (objects "
                    f"{', '.join(sorted(shading_offset)[:5])}"
                    f"{', ...' if len(shading_offset) > 5 else ''}): shaded as with 0")
    if deforming:
        report.warn(f"Deformation motion blur is only rendered for meshes (objects "
                    f"{', '.join(sorted(deforming)[:5])}{', ...' if len(deforming) > 5 else ''}): "
                    "their shape is the one at the shutter's middle")
    if not scene.instances and not grid_media:
        raise ExportError("Nothing to render: the scene has no visible geometry "
                          "(check the objects' render visibility)")
    if cache.world is None:
        world_report = Report()
        cache.world = (*export_world(bscene, world_report), world_report.warnings)
        cache.world_exports += 1
    scene.world_color, scene.world_texture, world_medium, world_warnings = cache.world
    for message in world_warnings:
        report.warn(message)
    scene.meshes = list(meshes.meshes)
    scene.materials, scene.textures = list(materials.materials), list(materials.textures)
    scene.media = list(materials.media)
    if world_medium is not None:
        scene.world_medium = len(scene.media)
        scene.media.append(world_medium)
    _add_grid_media(scene, grid_media)
    _check_volumes(scene, report)
    emissive = any(np.any(m.emission > 0) for m in scene.materials + scene.media)
    if not scene.lights and not emissive and not np.any(scene.world_color > 0):
        report.warn("The scene has no lights that emit: the image is black apart "
                    "from visible light shapes. Add a light or give one some power")
    _check_unsupported(bscene, report, blur is not None)
    t2 = time.perf_counter()
    if blur is not None:
        engine, frame, subframe = blur
        motion.sync_motion(engine, depsgraph, bscene, frame, subframe, scene, motion_keys,
                           motion_steps, motion_deform, int(bscene.mdlc.motion_instants),
                           compat)
    if timings is not None:
        timings.update(meshes=t_mesh, objects=t2 - t0 - t_mesh,
                       motion=time.perf_counter() - t2)
    return scene, region, report


def _add_grid_media(scene: Scene, media: list) -> None:
    """Each Volume object's medium, with a material of its own and the box
    of its voxels as its boundary (world space)."""
    for medium in media:
        scene.media.append(medium)
        scene.materials.append(Material(medium.name, volume=len(scene.media) - 1,
                                        surface=False))
        scene.meshes.append(grid_box(medium.density, medium.name))
        scene.instances.append(Instance(len(scene.meshes) - 1, np.eye(4),
                                        np.array([len(scene.materials) - 1], np.int32),
                                        name=medium.name))


def _check_volumes(scene: Scene, report) -> None:
    """Warn about meshes that hold a medium but are not closed (their
    inside is ill-defined: the medium fills what the ray's crossings say)."""
    open_meshes = sorted({scene.instances[k].name for k in _volume_instances(scene)
                          if not is_closed(scene.meshes[scene.instances[k].mesh])})
    if open_meshes:
        report.warn(f"Objects {', '.join(open_meshes[:5])}{', ...' if len(open_meshes) > 5 else ''} "
                    "hold a volume but their meshes are not closed: the volume fills only "
                    "between crossings of the surface and may leak")


def _volume_instances(scene: Scene) -> list[int]:
    mats = scene.materials
    return [k for k, inst in enumerate(scene.instances)
            if any(0 <= m < len(mats) and mats[m].volume >= 0 for m in inst.materials)]


def _check_unsupported(bscene, report, blur: bool):
    """Scene features MDLC does not render yet: say so instead of silently
    ignoring them."""
    if bscene.render.use_motion_blur and not blur:
        report.warn("Motion blur is only rendered by the render engine (F12 or blender -b): "
                    "objects are frozen at the frame")
    if not blur:
        return
    if getattr(getattr(bscene, "cycles", None), "rolling_shutter_type", "NONE") != "NONE":
        report.warn("Rolling shutter is not rendered by MDLC: the whole frame is exposed "
                    "at once")


def export_world(bscene, report):
    """The world as (radiance colour, equirectangular Texture or None,
    Medium of its Volume output or None)."""
    world = bscene.world
    if world is None:
        return np.zeros(3), None, None
    tree = world.node_tree if world.use_nodes else None
    output = None if tree is None else next(
        (n for n in tree.nodes if n.type == "OUTPUT_WORLD" and n.is_active_output), None)
    volume = output.inputs.get("Volume") if output is not None else None
    medium = export_medium(f"World '{world.name}'", volume, report) if volume else None
    return (*_world_background(world, tree, output, report), medium)


def _world_background(world, tree, output, report):
    """(radiance colour, equirectangular Texture or None): Background
    colour x strength, with an Environment Texture (equirectangular,
    default mapping) feeding its colour, or the world colour without nodes.
    Other node networks are warned about and rendered black."""
    if tree is None:
        return np.array(world.color[:3], np.float64), None
    surface = output.inputs["Surface"] if output is not None else None
    node = surface.links[0].from_node if surface is not None and surface.is_linked else None
    if node is None:
        return np.zeros(3), None
    unsupported = ("Only a uniform world colour or an equirectangular Environment Texture "
                   "is rendered by MDLC yet: the world is treated as black")
    if node.type != "BACKGROUND" or node.inputs["Strength"].is_linked:
        report.warn(unsupported)
        return np.zeros(3), None
    strength = max(float(node.inputs["Strength"].default_value), 0.0)
    color_in = node.inputs["Color"]
    if not color_in.is_linked:
        return np.maximum(np.array(color_in.default_value[:3], np.float64), 0.0) * strength, None
    env = color_in.links[0].from_node
    if (env.type != "TEX_ENVIRONMENT" or env.projection != "EQUIRECTANGULAR"
            or env.inputs["Vector"].is_linked):
        report.warn(unsupported)
        return np.zeros(3), None
    pixels = image_pixels(env.image, report, f"World '{world.name}'")
    interpolation = "Closest" if env.interpolation == "Closest" else "Linear"
    name = env.image.name if env.image is not None else "(none)"
    return np.full(3, strength), Texture(name, pixels, interpolation)
