"""Re-exporting only what changed: depsgraph updates -> the meshes,
materials and world to convert again, and the core stages to rebuild.

A SceneSync keeps one scene's ExportCache between exports (the viewport's
view_update, final renders with Persistent Data). Each export walks the
instances and lights again (transforms only: cheap) but converts only
meshes whose object reported a geometry update, materials that reported
an update, and the world after a world update; anything it has not seen
is converted on first use. What the export produced is then compared with
the previous export to name the stale core stages (PreparedScene): new
meshes, placements, visibility or slots -> "geometry"; a converted
material -> "materials"; lights or world that differ -> "lights".
"""
from __future__ import annotations

import pickle
from dataclasses import dataclass, field

import bpy

from .objects import ExportCache, export_scene


@dataclass
class Dirty:
    """What depsgraph updates say must be converted again: original
    object pointers with new geometry, original material pointers
    (None: every material, after a node group or image edit), the world."""
    objects: set = field(default_factory=set)
    materials: set | None = field(default_factory=set)
    world: bool = False


def dirty(updates) -> Dirty:
    """Read `depsgraph.updates` (evaluated IDs; their `original` is the
    key). An outliner visibility toggle arrives as a Scene or Collection
    update: the instance walk sees it, nothing is converted."""
    d = Dirty()
    for update in updates:
        ident = update.id
        original = ident.original if ident.original is not None else ident
        if isinstance(ident, bpy.types.Object):
            if update.is_updated_geometry:
                d.objects.add(original.as_pointer())
        elif isinstance(ident, bpy.types.Material):
            if d.materials is not None:
                d.materials.add(original.as_pointer())
        elif isinstance(ident, bpy.types.World):
            d.world = True
        elif isinstance(ident, bpy.types.Image) or (
                isinstance(ident, bpy.types.NodeTree) and not ident.is_embedded_data):
            d.materials = None
            d.world = True
    return d


def _placements(scene) -> list:
    """What the geometry stage reads of the instances, comparable."""
    return [tuple(scene.light_groups)] + [
        (i.mesh, i.matrix.tobytes(), i.materials.tobytes(), i.visible_camera,
         i.visible_shadow, i.holdout, i.shadow_terminator, i.lightgroup)
        for i in scene.instances]


def _emitters(scene) -> bytes:
    """What the light stage reads of lights and world, comparable."""
    texture = scene.world_texture
    return pickle.dumps((scene.lights, scene.world_color.tobytes(), scene.world_lightgroup,
                         None if texture is None else id(texture)))


class SceneSync:
    """One scene's exports in sequence, each reusing the last. `stats`
    after each export: meshes read and, of those, changed; materials
    converted; whether the world was; the stale stages."""

    def __init__(self):
        self.cache = ExportCache()
        self._placements = None
        self._emitters = None
        self.stats = {}

    def export(self, depsgraph, updates=None, camera=None):
        """(Scene, region, Report, stale stages). updates: the depsgraph's
        updates since the last export (None: the first export, or unknown
        changes: everything is converted again); camera: as export_scene."""
        if updates is None or self._too_much_garbage():
            self.__init__()
        else:
            d = dirty(updates)
            self.cache.meshes.forget(d.objects)
            self.cache.materials.forget(d.materials)
            if d.world:
                self.cache.world = None
        cache = self.cache
        before = (cache.meshes.exported, cache.materials.converted, cache.world_exports,
                  cache.meshes.changed)
        scene, region, report = export_scene(depsgraph, cache=cache, camera=camera)
        meshes = cache.meshes.exported - before[0]
        materials = cache.materials.converted - before[1]
        placements, emitters = _placements(scene), _emitters(scene)
        stale = set()
        if self._placements is None or placements != self._placements:
            stale.add("geometry")
        if self._placements is None or materials:
            stale.add("materials")
        if self._emitters is None or emitters != self._emitters:
            stale.add("lights")
        self._placements, self._emitters = placements, emitters
        self.stats = dict(meshes=meshes, meshes_changed=cache.meshes.changed - before[3],
                          materials=materials, world=cache.world_exports > before[2],
                          stale=stale)
        return scene, region, report, stale

    def _too_much_garbage(self) -> bool:
        """Meshes of edited objects stay in the cache unreferenced: start
        again once they outnumber the live ones."""
        live = {i for i in self.cache.meshes.index.values() if i >= 0}
        return len(self.cache.meshes.meshes) > 2 * len(live) + 16

