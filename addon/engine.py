"""The MDLC RenderEngine: export, render with mdlc_core, write passes."""
import time
import traceback
from dataclasses import replace

import bpy
import mdlc_core
from mdlc_core.renderer.memory import peak_resident_bytes
from mdlc_core.settings import CutSettings, LightSampling, VPLSettings

from . import denoise, passes
from .export import ExportError, export_scene
from .export.camera import camera_view_depth_of_field, view_camera
from .export.objects import motion_blur
from .export.sync import SceneSync
from .properties import PREVIEW
from .viewport import LIVE, ViewportSession

#: The outcome of the last render in this session, for scripts and the CLI:
#: {'error': str or None, 'warnings': [...], 'stats': RenderStats or None,
#: 'denoised': bool, 'rebuilt': the prepared stages rebuilt with Persistent
#: Data (None without)}.
last_render = {"error": None, "warnings": [], "stats": None}


def pixel_filter(scene) -> tuple[str, float]:
    """The scene's pixel filter as Cycles reads it (Film > Pixel Filter),
    so both engines filter alike; Blender's own filter_size without Cycles."""
    cycles = getattr(scene, "cycles", None)
    if cycles is not None and hasattr(cycles, "pixel_filter_type"):
        return cycles.pixel_filter_type, float(cycles.filter_width)
    return "BLACKMAN_HARRIS", float(scene.render.filter_size)


def render_settings(scene, region) -> mdlc_core.RenderSettings:
    s = scene.mdlc
    kind, width = pixel_filter(scene)
    return mdlc_core.RenderSettings(
        method=s.method,
        cut=CutSettings(error_ratio=s.error_ratio, floor=s.error_floor, max_cut=s.max_cut),
        indirect=VPLSettings(paths=s.indirect_paths, bounces=s.indirect_bounces,
                             clamp=s.indirect_clamp, seed=s.seed,
                             compensation=s.indirect_compensation,
                             importance=s.camera_importance),
        eye_samples=s.eye_samples, edge_samples=s.edge_samples,
        volume_samples=s.volume_samples, filter_type=kind,
        filter_width=width, region=region, seed=s.seed,
        lights=LightSampling(area=s.area_light_samples, sphere=s.sphere_light_samples,
                             sun=s.sun_samples, emission=s.emission_samples,
                             world=s.world_samples, seed=s.seed,
                             world_importance=s.camera_importance))


def preview_settings(scene) -> mdlc_core.RenderSettings:
    """render_settings at preview quality (properties.PREVIEW), never
    dearer than the scene's own: the rendered viewport and material
    previews."""
    st = render_settings(scene, None)
    p = PREVIEW
    lights = st.lights
    return replace(
        st, eye_samples=min(st.eye_samples, p["eye_samples"]),
        edge_samples=min(st.edge_samples, p["edge_samples"]),
        cut=replace(st.cut, error_ratio=max(st.cut.error_ratio, p["error_ratio"])),
        indirect=replace(st.indirect, paths=min(st.indirect.paths, p["indirect_paths"])),
        lights=replace(lights, area=min(lights.area, p["area_light_samples"]),
                       sphere=min(lights.sphere, p["sphere_light_samples"]),
                       sun=min(lights.sun, p["sun_samples"]),
                       emission=min(lights.emission, p["emission_samples"]),
                       world=min(lights.world, p["world_samples"])))


def _mib(n: int) -> float:
    return n / 2 ** 20


class MDLCRenderEngine(bpy.types.RenderEngine):
    bl_idname = "MDLC"
    bl_label = "MDLC"
    bl_use_preview = True
    bl_use_postprocess = True
    bl_use_eevee_viewport = True
    bl_use_shading_nodes_custom = False

    def render(self, depsgraph):
        last_render.update(error=None, warnings=[], stats=None, denoised=False, rebuilt=None)
        scene = depsgraph.scene
        t0 = time.perf_counter()
        timings = {}
        try:
            renderer = self._prepare(depsgraph, timings)
        except ExportError as e:
            self._fail(str(e))
            return
        except Exception as e:  # a bug: say so visibly instead of a black frame
            traceback.print_exc()
            self._fail(f"MDLC could not prepare the scene: {type(e).__name__}: {e}")
            return
        renderer.stats.seconds["export"] = time.perf_counter() - t0 - sum(
            renderer.stats.seconds.values())
        x0, y0, x1, y1 = renderer.region()
        self.update_memory_stats(memory_used=_mib(renderer.prepared.nbytes()),
                                 memory_peak=_mib(peak_resident_bytes()))
        # Blender's render result already covers just the border: (0, 0) is its
        # corner. Every path out of here must end it: an open result crashes
        # Blender's file output.
        result = self.begin_result(0, 0, x1 - x0, y1 - y0)
        last_update = [time.perf_counter()]

        def on_band(fraction, output):
            self.update_progress(fraction)
            self.update_stats("", f"MDLC | {int(100 * fraction)}% | "
                                  f"{renderer.tracer.shadow_rays / 1e6:.1f} M shadow rays")
            if time.perf_counter() - last_update[0] > 1.0:
                passes.write_passes(result, output)
                self.update_result(result)
                last_update[0] = time.perf_counter()

        try:
            output = renderer.render(on_band=on_band, cancelled=self.should_stop)
        except mdlc_core.Cancelled:
            self.end_result(result, cancel=True)
            last_render["error"] = "cancelled"
            return
        except Exception as e:
            traceback.print_exc()
            self.end_result(result, cancel=True)
            self._fail(f"MDLC failed: {type(e).__name__}: {e}")
            return
        try:
            extra = passes.light_group_passes(output, renderer.scene.light_groups)
            extra.update(self._denoise(scene, output))
            passes.write_passes(result, output, extra)
        except Exception as e:
            traceback.print_exc()
            self.end_result(result, cancel=True)
            self._fail(f"MDLC could not write its passes: {type(e).__name__}: {e}")
            return
        self.end_result(result)
        stats = output.stats
        last_render["stats"] = stats
        if stats.camera_inside:
            msg = ("The camera sees only back faces: it is probably inside an object. "
                   "Move the camera or hide the object from the camera")
            self.report({"WARNING"}, msg)
            last_render["warnings"].append(msg)
        nonfinite = passes.nonfinite_warning(stats)
        if nonfinite:
            self.report({"WARNING"}, nonfinite)
            last_render["warnings"].append(nonfinite)
        if stats.dropped_triangles:
            self.report({"INFO"}, f"{stats.dropped_triangles} degenerate triangles "
                                  "(zero area or NaN) were skipped")
        self.update_stats("", f"MDLC | {stats.summary()}")
        print(f"MDLC: {stats.summary()}")

    def _prepare(self, depsgraph, timings) -> mdlc_core.Renderer:
        """Export and prepare. A material preview renders at preview quality
        without warnings; with Persistent Data (and no motion blur) the
        export and the prepared stages the depsgraph's updates leave
        unchanged are kept from the last render of this engine."""
        scene = depsgraph.scene
        keep = (scene.render.use_persistent_data and not self.is_preview
                and not motion_blur(scene, depsgraph.view_layer))
        if not keep:
            self.persistent = self.persistent_renderer = None
        elif getattr(self, "persistent", None) is None:
            self.persistent, self.persistent_renderer = SceneSync(), None
        sync = self.persistent
        if sync is not None:
            # Until a preparation succeeded, every update is unknown: export all.
            first = self.persistent_renderer is None
            core_scene, region, report, stale = sync.export(
                depsgraph, None if first else depsgraph.updates)
        else:
            core_scene, region, report = export_scene(depsgraph, timings, engine=self)
        if not self.is_preview:
            for w in report.warnings:
                self.report({"WARNING"}, w)
            last_render["warnings"] = list(report.warnings)
        self.update_stats("", "MDLC | Preparing scene")
        settings = (replace(preview_settings(scene), region=region) if self.is_preview
                    else replace(render_settings(scene, region),
                                 light_passes=passes.wants_light_passes(depsgraph.view_layer)))
        if sync is None:
            return mdlc_core.Renderer(core_scene, settings)
        renderer = mdlc_core.Renderer(core_scene, settings,
                                      previous=self.persistent_renderer, changed=stale)
        self.persistent_renderer = renderer
        last_render["rebuilt"] = sorted(renderer.prepared.rebuilt)
        return renderer

    # The rendered viewport. Its ViewportSession (viewport.py) renders on
    # its own thread and never touches this engine; view_update exports on
    # the main thread, view_draw restarts for a moved view and draws.

    def view_update(self, context, depsgraph):
        session = getattr(self, "session", None)
        if session is None:
            session = self.session = ViewportSession()
            session.sync = SceneSync()
            updates = None
        else:
            updates = depsgraph.updates
            if not len(updates):
                return
        region, view = context.region, context.region_data
        session.view = _view_key(region, view)
        try:
            scene, _, report, stale = session.sync.export(depsgraph, updates,
                                                          _region_camera(region, view,
                                                                         depsgraph))
        except Exception as e:  # shown in the viewport's header, as a final render would
            if not isinstance(e, ExportError):
                traceback.print_exc()
            session.error = str(e) if isinstance(e, ExportError) else (
                f"MDLC could not export the scene: {type(e).__name__}: {e}")
            session.sync = SceneSync()  # the next update exports everything again
            return
        for w in report.warnings:
            print(f"MDLC viewport: {w}")
        _submit(session, scene, stale, depsgraph.scene)

    def view_draw(self, context, depsgraph):
        session = getattr(self, "session", None)
        if session is None:
            return
        region, view = context.region, context.region_data
        key = _view_key(region, view)
        if key != session.view and session.scene is not None:
            session.view = key
            camera = _region_camera(region, view, depsgraph)
            _submit(session, replace(session.scene, camera=camera), (), depsgraph.scene)
        frame = session.frame
        if session.error is not None:
            self.update_stats("", session.error)
        elif frame is not None:
            self.update_stats("", f"MDLC | {frame.status} | {frame.seconds:.1f} s")
        if frame is not None:
            display = getattr(self, "display", None)
            if display is None:
                from .display import Display  # the gpu module exists only with a window
                display = self.display = Display()
            display.upload(frame.pixels)
            display.draw(self, depsgraph.scene, region.width, region.height)
            session.drawn = frame
        renderer = session.renderer
        if renderer is not None:
            self.update_memory_stats(memory_used=_mib(renderer.prepared.nbytes()),
                                     memory_peak=_mib(peak_resident_bytes()))
        if session.busy and not bpy.app.timers.is_registered(_redraw_rendered_views):
            bpy.app.timers.register(_redraw_rendered_views, first_interval=REDRAW_EVERY)

    def __del__(self):
        session = getattr(self, "session", None)
        if session is not None:
            session.stop()

    def _denoise(self, scene, output) -> dict:
        """With Denoise on, Combined becomes the denoised image and the
        Noisy Image pass keeps it as rendered ({pass: array} for
        write_passes); a library failure is reported and leaves Combined
        as rendered."""
        if not scene.mdlc.use_denoising:
            return {}
        t0 = time.perf_counter()
        try:
            clean = denoise.denoise(output.combined, output.diffuse_color, output.normal)
        except denoise.DenoiseError as e:
            self.report({"WARNING"}, f"{e}; the image is not denoised")
            last_render["warnings"].append(str(e))
            return {}
        noisy, output.combined = output.combined, clean
        output.stats.seconds["denoise"] = time.perf_counter() - t0
        last_render["denoised"] = True
        return {passes.NOISY: noisy}

    def should_stop(self) -> bool:
        """True once the user cancelled (Esc, or closing the render window)."""
        return self.test_break()

    def _fail(self, message: str):
        last_render["error"] = message
        self.report({"ERROR"}, message)
        self.error_set(message)

    def update_render_passes(self, scene=None, renderlayer=None):
        passes.register_passes(self, scene, renderlayer)


REDRAW_EVERY = 0.05  # seconds between checks for a new viewport image


def _redraw_rendered_views():
    """A timer: when a viewport session has an image it has not drawn, redraw
    the 3D views in Rendered shading so view_draw shows it (the worker
    cannot tag the engine, which Blender may free under it). Drawing only
    new images keeps software OpenGL from taking the render's cores. Stops
    when no session is busy."""
    sessions = list(LIVE)
    if any(s.frame is not None and s.frame is not s.drawn for s in sessions):
        for window in bpy.context.window_manager.windows:
            for area in window.screen.areas:
                if area.type == "VIEW_3D" and area.spaces.active.shading.type == "RENDERED":
                    area.tag_redraw()
    return REDRAW_EVERY if any(s.busy for s in sessions) else None


def _region_camera(region, view, depsgraph) -> mdlc_core.Camera:
    """The camera of a 3D view's region (its projection and view matrices),
    in camera view with the scene camera's depth of field."""
    camera = view_camera(view.window_matrix, view.view_matrix, region.width, region.height)
    if view.view_perspective == "CAMERA":
        camera = camera_view_depth_of_field(camera, depsgraph)
    return camera


def _submit(session, core_scene, stale, bscene):
    """Hand a core scene to the viewport's session at preview quality, with
    the scene's viewport time limit and denoising."""
    s = bscene.mdlc
    session.submit(core_scene, stale, preview_settings(bscene), s.preview_time_limit,
                   s.use_viewport_denoising)


def _view_key(region, view) -> tuple:
    """What a view_draw compares to see that the view moved or resized."""
    return (region.width, region.height, tuple(map(tuple, view.window_matrix)),
            tuple(map(tuple, view.view_matrix)))


def register():
    bpy.utils.register_class(MDLCRenderEngine)


def unregister():
    bpy.utils.unregister_class(MDLCRenderEngine)
