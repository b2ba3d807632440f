"""Panels: MDLC's own settings, plus Blender's and Cycles' panels opened to
the engine: the generic ones (format, output, colour management) and those
that draw what MDLC exports (material slots and surface, light, world,
depth of field, object visibility and shadow terminator)."""
import bpy

ENGINE = "MDLC"
# Blender panels that make sense for any engine, shown for MDLC too.
_BORROWED_ENGINE = "BLENDER_RENDER"
_SKIP = ("EEVEE", "eevee", "workbench", "WORKBENCH")
# Panels, by name, that draw the settings MDLC reads as Cycles does
# (sub-panels listed with their parents); a tuple holds one panel's names
# in different Blender versions. Missing ones (Cycles disabled) are skipped.
SHARED_PANELS = (
    "CYCLES_PT_context_material", "CYCLES_MATERIAL_PT_surface", "CYCLES_MATERIAL_PT_volume",
    "CYCLES_LIGHT_PT_light", "CYCLES_LIGHT_PT_beam_shape",
    "CYCLES_WORLD_PT_surface",
    "DATA_PT_camera_dof", "DATA_PT_camera_dof_aperture",
    "CYCLES_OBJECT_PT_visibility", "CYCLES_OBJECT_PT_visibility_ray_visibility",
    ("OBJECT_PT_shadow_terminator", "CYCLES_OBJECT_PT_shading_shadow_terminator"),  # 5.0, 4.3
)
SHARED_NAMES = {n for entry in SHARED_PANELS
                for n in ((entry,) if isinstance(entry, str) else entry)}


def missing_panels(names) -> list:
    """The SHARED_PANELS entries none of whose names is in `names` (for checks)."""
    return [entry for entry in SHARED_PANELS
            if not set((entry,) if isinstance(entry, str) else entry) & set(names)]


class MDLC_PT_sampling(bpy.types.Panel):
    bl_label = "Sampling"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"
    COMPAT_ENGINES = {ENGINE}

    @classmethod
    def poll(cls, context):
        return context.engine == ENGINE

    def draw(self, context):
        s = context.scene.mdlc
        layout = self.layout
        layout.use_property_split = True
        layout.prop(s, "method")
        col = layout.column()
        col.active = s.method != "EXACT"  # the cut settings of MDLC and Lightcuts
        col.prop(s, "error_ratio")
        col.prop(s, "error_floor")
        col.prop(s, "max_cut")
        layout.prop(s, "eye_samples")
        col = layout.column(heading="Light Points")
        col.prop(s, "area_light_samples", text="Area")
        col.prop(s, "sphere_light_samples", text="Sphere")
        col.prop(s, "sun_samples", text="Sun")
        col.prop(s, "emission_samples", text="Emission")
        col.prop(s, "world_samples", text="World")
        col = layout.column(heading="Indirect")
        col.prop(s, "indirect_paths", text="Paths")
        sub = col.column()
        sub.active = s.indirect_paths > 0
        sub.prop(s, "indirect_bounces", text="Bounces")
        sub.prop(s, "indirect_clamp", text="Clamp")
        layout.prop(s, "seed")
        cycles = getattr(context.scene, "cycles", None)
        if cycles is not None and hasattr(cycles, "pixel_filter_type"):
            col = layout.column(heading="Pixel Filter")
            col.prop(cycles, "pixel_filter_type", text="Type")
            col.prop(cycles, "filter_width", text="Width")


class MDLC_PT_passes(bpy.types.Panel):
    bl_label = "Passes"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "view_layer"
    COMPAT_ENGINES = {ENGINE}

    @classmethod
    def poll(cls, context):
        return context.engine == ENGINE

    def draw(self, context):
        vl = context.view_layer
        layout = self.layout
        layout.use_property_split = True
        col = layout.column(heading="Data")
        col.prop(vl, "use_pass_combined")
        col.prop(vl, "use_pass_z")
        col.prop(vl, "use_pass_normal")
        col = layout.column(heading="Light")
        col.prop(vl, "use_pass_diffuse_color", text="Diffuse Color")
        col = layout.column(heading="Lightcuts")
        col.prop(vl.mdlc, "use_pass_gather_points")
        col.prop(vl.mdlc, "use_pass_cut_size")
        col.prop(vl.mdlc, "use_pass_shadow_rays")
        col.prop(vl.mdlc, "use_pass_error_bound")


_classes = (MDLC_PT_sampling, MDLC_PT_passes)


def _borrowed_panels():
    for name in dir(bpy.types):
        cls = getattr(bpy.types, name)
        engines = getattr(cls, "COMPAT_ENGINES", None)
        if not isinstance(engines, set):
            continue
        generic = _BORROWED_ENGINE in engines and not any(s in name for s in _SKIP)
        if generic or name in SHARED_NAMES:
            yield cls


def register():
    for c in _classes:
        bpy.utils.register_class(c)
    for p in list(_borrowed_panels()):
        # A set inherited from a base class (Cycles' panels share one) is
        # copied first: adding to it would open every panel of that base.
        p.COMPAT_ENGINES = set(p.COMPAT_ENGINES) | {ENGINE}


def unregister():
    for p in list(_borrowed_panels()):
        p.COMPAT_ENGINES = set(p.COMPAT_ENGINES) - {ENGINE}
    for c in reversed(_classes):
        bpy.utils.unregister_class(c)
