"""The prepared scene: everything built once per scene before any pixel is
shaded (camera model, world-space geometry and its Embree scenes, the
material table, every light point including the VPLs, the light tree and its
node bounds, the pixel filter), with the preparation's counts and timings.
"""
from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..camera.model import CameraModel
from ..camera.pixel_filter import PixelFilter
from ..cuts import arrays
from ..lights.emissive import emissive_light_points
from ..lights.importance import pilot_points, plan_paths, world_guide
from ..lights.points import LightPoints
from ..lights.scene_lights import discretise_lights
from ..lights.tree import build_light_tree
from ..lights.visible import visible_shapes
from ..lights.vpl import clamp_distance, trace_vpls
from ..lights.world import world_grid, world_light_points
from ..sampling import stable_seed
from ..scene import Scene
from ..settings import METHODS, RenderSettings
from ..shading.table import MaterialTable
from ..trace.geometry import build_geometry
from ..trace.tracer import Tracer
from ..volume.emission import volume_light_points
from ..volume.media import media_table
from ..volume.tracing import MediaTracer
from .film import RenderStats


STAGES = ("geometry", "materials", "lights")
"""What a PreparedScene builds, in dependency order: geometry (world-space
triangles, their Embree scenes), materials (the material table) and
lights (every light point, VPLs included, and the light tree). The
camera and pixel filter are cheap and built every time."""


def light_inputs(settings: RenderSettings) -> tuple:
    """The settings the light stage depends on: a change rebuilds it."""
    # (compensation adds gather points, not light points)
    return (settings.lights, replace(settings.indirect, compensation=False), settings.method,
            settings.exact_below,
            settings.tree_builder)


class PreparedScene:
    """A scene and its settings prepared for shading: camera, geometry,
    tracer, materials, media (volume.tracing.MediaTracer; None without
    media), lights (LightPoints, VPLs included) and
    light_arrays (the same for the compiled kernels), tree and light_nodes
    (LightTree and its kernel arrays; None when the method sums every pair
    exactly), shapes (the light shapes eye rays see), filter,
    normal_scale (the gather trees' normal weight) and stats (RenderStats
    with the preparation's counts and `seconds` per stage built).

    previous: an earlier PreparedScene of the same scene, whose stages this
    one takes over unless they are in `changed` (a subset of STAGES; the
    caller says what it edited: meshes or instances -> "geometry", a
    material -> "materials", a light or the world -> "lights"). A rebuilt
    stage rebuilds the ones after it that read it (geometry and materials
    -> lights), and light settings that differ rebuild the lights.
    `rebuilt` is the set of stages this one built."""

    def __init__(self, scene: Scene, settings: RenderSettings,
                 previous: PreparedScene | None = None, changed=STAGES):
        if settings.method not in METHODS:
            raise ValueError(f"unknown method {settings.method!r}")
        stale = set(STAGES) if previous is None or (
            scene.time_instants != previous.scene.time_instants) else set(changed)
        if stale & {"geometry", "materials"} or (
                previous is not None and light_inputs(settings) != light_inputs(
                    previous.settings)):
            stale.add("lights")
        self.rebuilt = frozenset(stale)
        self.scene = scene
        self.settings = settings
        self.stats = RenderStats(width=scene.camera.width, height=scene.camera.height,
                                 method=settings.method)
        self.camera = CameraModel(scene.camera)
        self.filter = PixelFilter(settings.filter_type, settings.filter_width)
        if "geometry" in stale:
            self._build_geometry(previous)
        else:
            self._take(previous, "geometry", "tracer", "normal_scale")
        self.stats.triangles = self.geometry.triangle_count
        self.stats.dropped_triangles = self.geometry.dropped_triangles
        if "materials" in stale:
            self.materials = MaterialTable(scene)
        else:
            self._take(previous, "materials")
        if stale & {"geometry", "materials"}:
            table = media_table(scene, self.geometry)
            self.media = MediaTracer(table, self.tracer, self.geometry) if table else None
        else:
            self._take(previous, "media")
        if "lights" in stale:
            self._build_lights()
        else:
            self._take(previous, "lights", "light_arrays", "shapes", "tree", "light_nodes")
            for name in ("vpls", "light_paths", "light_points", "lights_per_instant"):
                setattr(self.stats, name, getattr(previous.stats, name))
        # Gather points compensate the clamp's light where VPLs clamp
        # (gather/compensation.py): radius m, 0 for none.
        indirect = settings.indirect
        self.compensation_radius = 0.0
        if self.stats.vpls and indirect.compensation and indirect.clamp > 0:
            self.compensation_radius = clamp_distance(self.geometry, indirect.clamp)

    def _take(self, previous: PreparedScene, *names):
        for name in names:
            setattr(self, name, getattr(previous, name))

    def _build_geometry(self, previous: PreparedScene | None):
        t0 = time.perf_counter()
        self.geometry = g = build_geometry(
            self.scene, (previous.scene, previous.geometry) if previous is not None else None)
        t1 = time.perf_counter()
        self.tracer = Tracer(g, self.scene.meshes,
                             previous.tracer if previous is not None else None)
        # The gather trees' split key weighs normals by the scene diagonal / 8.
        v = g.vertices
        self.normal_scale = float(np.linalg.norm(v.max(0) - v.min(0))) / 8.0 if len(v) else 1.0
        self.stats.seconds.update(geometry=t1 - t0, bvh=time.perf_counter() - t1)

    def _build_lights(self):
        t0 = time.perf_counter()
        scene, settings = self.scene, self.settings
        sampling = settings.lights
        direct = discretise_lights(scene.lights, sampling)
        groups = np.array([scene.group_index(light.lightgroup) for light in scene.lights],
                          np.int32)
        direct.group = groups[direct.source] if len(direct) else direct.group
        pilot = None
        if (sampling.world_importance or settings.indirect.importance) and len(
                self.geometry.triangles):
            pilot = pilot_points(self.camera, self.geometry, self.materials, self.tracer,
                                 sampling.seed)
        guide = (world_guide(pilot, self.tracer, stable_seed(sampling.seed, "guide"))
                 if sampling.world_importance else None)
        grid = world_grid(scene, guide)
        world = world_light_points(scene, sampling, grid)
        world.group[:] = scene.group_index(scene.world_lightgroup)
        parts = [direct, emissive_light_points(self.geometry, self.materials, sampling.emission,
                                               sampling.seed)]
        if self.media is not None:
            parts.append(volume_light_points(self.media, self.geometry, sampling.emission,
                                             sampling.seed))
        self.lights = LightPoints.concatenate(parts + [world])
        # Light paths leave the world along directions of their own (as many
        # as paths), not the `world` few: through a window, which of those
        # few pass it would set the indirect light's level (+-10% by seed
        # with 1,024).
        paths = settings.indirect.paths
        emitters = self.lights
        if len(world) and paths > sampling.world:
            many = world_light_points(scene, replace(sampling, world=paths), grid)
            many.group[:] = world.group[0]
            emitters = LightPoints.concatenate(parts + [many])
        vpls = self._trace_vpls(emitters, pilot)
        self.lights = LightPoints.concatenate([self.lights, vpls])
        self.stats.vpls = len(vpls)
        self.stats.light_points = len(self.lights)
        timed = int((self.lights.time >= 0).sum())
        self.stats.lights_per_instant = (len(self.lights) - timed
                                         + timed / max(1, scene.time_instants))
        t1 = time.perf_counter()
        self.light_arrays = arrays.light_arrays(self.lights)
        self.shapes = visible_shapes(scene.lights, groups)
        self.tree = self.light_nodes = None
        # A few hundred light points are cheaper summed exactly than cut: a
        # cut node costs about ten times an exact pair in bookkeeping.
        if settings.method != "EXACT" and len(self.lights) > settings.exact_below:
            self.tree = build_light_tree(self.lights, settings.tree_builder)
            self.light_nodes = arrays.light_nodes(self.tree)
        self.stats.seconds.update(lights=t1 - t0, light_tree=time.perf_counter() - t1)

    def _trace_vpls(self, emitters: LightPoints, pilot) -> LightPoints:
        """The VPLs of paths from `emitters`; with importance and pilot
        points (lights/importance.py; None without geometry), where the
        camera looks (a pilot batch plans the paths). They depend on the
        camera then, yet a moved camera keeps them: any camera's VPLs are
        unbiased, only less useful elsewhere."""
        indirect = self.settings.indirect

        def trace(settings, accept=None):
            return trace_vpls(emitters, self.geometry, self.materials, self.tracer,
                              settings, self.scene.time_instants, self.media, accept)
        self.stats.light_paths = indirect.paths
        if pilot is None or not (indirect.importance and indirect.paths > 0
                                      and indirect.bounces > 0):
            return trace(indirect)
        clamp2 = clamp_distance(self.geometry, indirect.clamp) ** 2
        plan = plan_paths(trace, indirect, pilot, clamp2, self.tracer)
        self.stats.light_paths = plan.paths
        return trace(replace(indirect, paths=plan.paths), plan.thinning)

    def nbytes(self) -> int:
        """Bytes held by the prepared scene's arrays (geometry, light points
        and their kernel copies, light tree nodes); Embree's own BVH memory
        is not visible from Python."""
        parts = [vars(self.geometry).values(), vars(self.lights).values(), self.light_arrays,
                 self.light_nodes or ()]
        return int(sum(v.nbytes for part in parts for v in part if isinstance(v, np.ndarray)))
