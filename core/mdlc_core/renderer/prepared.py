"""The prepared scene: everything built once per scene before any pixel is
shaded (camera model, world-space geometry and its Embree scenes, the
material table, every light point including the VPLs, the light tree and its
node bounds, the pixel filter), with the preparation's counts and timings.
"""
from __future__ import annotations

import time

import numpy as np

from ..bsdf.materials import MaterialTable
from ..camera.model import CameraModel
from ..camera.pixel_filter import PixelFilter
from ..cuts import arrays
from ..lights.emissive import emissive_light_points
from ..lights.points import LightPoints
from ..lights.scene_lights import discretise_lights
from ..lights.tree import build_light_tree
from ..lights.visible import visible_shapes
from ..lights.vpl import trace_vpls
from ..lights.world import world_light_points
from ..scene import Scene
from ..settings import METHODS, RenderSettings
from ..trace.geometry import build_geometry
from ..trace.tracer import Tracer
from .film import RenderStats


class PreparedScene:
    """A scene and its settings prepared for shading: camera, geometry,
    tracer, materials, lights (LightPoints, VPLs included) and
    light_arrays (the same for the compiled kernels), tree and light_nodes
    (LightTree and its kernel arrays; None when the method sums every pair
    exactly), shapes (the light shapes eye rays see), filter,
    normal_scale (the gather trees' normal weight) and stats (RenderStats
    with the preparation's counts and `seconds` per stage)."""

    def __init__(self, scene: Scene, settings: RenderSettings):
        t0 = time.perf_counter()
        self.scene = scene
        self.settings = settings
        self.stats = RenderStats(width=scene.camera.width, height=scene.camera.height)
        self.camera = CameraModel(scene.camera)
        self.geometry = build_geometry(scene)
        self.stats.triangles = self.geometry.triangle_count
        self.stats.dropped_triangles = self.geometry.dropped_triangles
        t1 = time.perf_counter()
        g = self.geometry
        self.tracer = Tracer(g.vertices, g.triangles, g.camera_mask, g.shadow_mask, g.tri_time)
        t2 = time.perf_counter()
        self.materials = MaterialTable(scene)
        sampling = settings.lights
        self.lights = LightPoints.concatenate([
            discretise_lights(scene.lights, sampling),
            emissive_light_points(self.geometry, self.materials, sampling.emission,
                                  sampling.seed),
            world_light_points(scene, sampling)])
        vpls = trace_vpls(self.lights, self.geometry, self.materials, self.tracer,
                          settings.indirect, scene.time_instants)
        self.lights = LightPoints.concatenate([self.lights, vpls])
        self.stats.vpls = len(vpls)
        self.stats.light_points = len(self.lights)
        timed = int((self.lights.time >= 0).sum())
        self.stats.lights_per_instant = (len(self.lights) - timed
                                         + timed / max(1, scene.time_instants))
        self.filter = PixelFilter(settings.filter_type, settings.filter_width)
        t3 = time.perf_counter()
        if settings.method not in METHODS:
            raise ValueError(f"unknown method {settings.method!r}")
        self.stats.method = settings.method
        self.light_arrays = arrays.light_arrays(self.lights)
        self.shapes = visible_shapes(scene.lights)
        self.tree = self.light_nodes = None
        # A few hundred light points are cheaper summed exactly than cut: a
        # cut node costs about ten times an exact pair in bookkeeping.
        if settings.method != "EXACT" and len(self.lights) > settings.exact_below:
            self.tree = build_light_tree(self.lights, settings.tree_builder, sampling.seed,
                                         settings.cut.representatives)
            self.light_nodes = arrays.light_nodes(self.tree)
        # The gather trees' split key weighs normals by the scene diagonal / 8.
        v = g.vertices
        self.normal_scale = float(np.linalg.norm(v.max(0) - v.min(0))) / 8.0 if len(v) else 1.0
        t4 = time.perf_counter()
        self.stats.seconds.update(geometry=t1 - t0, bvh=t2 - t1, lights=t3 - t2,
                                  light_tree=t4 - t3)
