"""Panels: MDLC's own settings, plus Blender's and Cycles' panels opened to
the engine: the generic ones (format, output, colour management) and those
that draw what MDLC exports (material slots and surface, light, world,
depth of field, object visibility and shadow terminator)."""
import bpy

from .properties import PREVIEW

ENGINE = "MDLC"
# Blender panels that make sense for any engine, shown for MDLC too.
_BORROWED_ENGINE = "BLENDER_RENDER"
_SKIP = ("EEVEE", "eevee", "workbench", "WORKBENCH")
# Panels, by name, that draw the settings MDLC reads as Cycles does
# (sub-panels listed with their parents); a tuple holds one panel's names
# in different Blender versions. Missing ones (Cycles disabled) are skipped.
SHARED_PANELS = (
    "CYCLES_PT_context_material", "CYCLES_MATERIAL_PT_surface", "CYCLES_MATERIAL_PT_volume",
    "CYCLES_WORLD_PT_surface",
    "DATA_PT_camera_dof", "DATA_PT_camera_dof_aperture",
    "CYCLES_OBJECT_PT_visibility", "CYCLES_OBJECT_PT_visibility_ray_visibility",
    "CYCLES_RENDER_PT_motion_blur", "CYCLES_RENDER_PT_motion_blur_curve",
    "CYCLES_OBJECT_PT_motion_blur",
    ("OBJECT_PT_shadow_terminator", "CYCLES_OBJECT_PT_shading_shadow_terminator"),  # 5.0, 4.3
)
SHARED_NAMES = {n for entry in SHARED_PANELS
                for n in ((entry,) if isinstance(entry, str) else entry)}


def _mesh_object(context):
    ob = context.object
    return ob is not None and ob.type in {"MESH", "CURVE", "SURFACE", "FONT", "META"}


# Cycles' panels poll `CyclesButtonsPanel.poll(context)`, which reads the set
# its base class shares, not the panel's own: for MDLC they get these polls.
_MDLC_POLLS = {
    "CYCLES_PT_context_material": lambda c: c.material or c.object,
    "CYCLES_MATERIAL_PT_surface": lambda c: c.material,
    "CYCLES_MATERIAL_PT_volume": lambda c: c.material,
    "CYCLES_WORLD_PT_surface": lambda c: c.world,
    "CYCLES_OBJECT_PT_visibility": lambda c: c.object,
    "CYCLES_OBJECT_PT_visibility_ray_visibility": lambda c: c.object,
    "CYCLES_OBJECT_PT_shading_shadow_terminator": _mesh_object,
    "CYCLES_RENDER_PT_motion_blur": lambda c: True,
    "CYCLES_RENDER_PT_motion_blur_curve": lambda c: True,
    "CYCLES_OBJECT_PT_motion_blur": lambda c: c.object is not None and (
        _mesh_object(c) or c.object.type == "CAMERA"
        or (c.object.instance_type == "COLLECTION" and c.object.instance_collection)),
}


def _open_poll(cls, condition):
    """Replace cls.poll by one that applies `condition` under MDLC and the
    original otherwise (kept as cls._mdlc_original_poll for unregister)."""
    if "_mdlc_original_poll" in cls.__dict__:
        return
    original = cls.__dict__.get("poll")
    cls._mdlc_original_poll = original

    def poll(klass, context):
        if context.engine == ENGINE:
            return bool(condition(context))
        return original.__get__(None, klass)(context) if original is not None else True

    cls.poll = classmethod(poll)


def _close_poll(cls):
    if "_mdlc_original_poll" in cls.__dict__:
        original = cls.__dict__["_mdlc_original_poll"]
        if original is None:
            del cls.poll
        else:
            cls.poll = original
        del cls._mdlc_original_poll


def missing_panels(names) -> list:
    """The SHARED_PANELS entries none of whose names is in `names` (for checks)."""
    return [entry for entry in SHARED_PANELS
            if not set((entry,) if isinstance(entry, str) else entry) & set(names)]




class MDLC_OT_sampling_preset(bpy.types.Operator):
    """Set the sampling settings for a quick preview or a final render"""
    bl_idname = "mdlc.sampling_preset"
    bl_label = "Sampling Preset"
    bl_options = {"REGISTER", "UNDO"}
    preset: bpy.props.EnumProperty(items=[
        ("PREVIEW", "Preview", "Looser error ratio, 4 eye samples, fewer light points and "
                               "indirect paths: several times faster, visibly noisier"),
        ("FINAL", "Final", "The defaults: 2% error ratio, 16 eye samples")])

    def execute(self, context):
        s = context.scene.mdlc
        for name, value in PREVIEW.items():
            setattr(s, name, value if self.preset == "PREVIEW"
                    else s.bl_rna.properties[name].default)
        return {"FINISHED"}


class _MDLCPanel:
    """MDLC's own Properties panels (bl_context: the tab, render by default)."""
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"
    COMPAT_ENGINES = {ENGINE}

    @classmethod
    def poll(cls, context):
        return context.engine == ENGINE


class MDLC_PT_sampling(_MDLCPanel, bpy.types.Panel):
    bl_label = "Sampling"

    def draw(self, context):
        s = context.scene.mdlc
        layout = self.layout
        row = layout.row(align=True)
        for preset, label in (("PREVIEW", "Preview"), ("FINAL", "Final")):
            row.operator(MDLC_OT_sampling_preset.bl_idname, text=label).preset = preset
        layout.use_property_split = True
        layout.prop(s, "method")
        layout.prop(s, "eye_samples")
        layout.prop(s, "edge_samples")
        layout.prop(s, "volume_samples")
        row = layout.row()
        row.active = context.scene.render.use_motion_blur
        row.prop(s, "motion_instants")
        layout.prop(s, "seed")
        layout.prop(s, "use_denoising")
        layout.prop(s, "use_viewport_denoising")
        layout.prop(s, "preview_time_limit")


class MDLC_PT_sampling_cuts(_MDLCPanel, bpy.types.Panel):
    bl_label = "Cuts"
    bl_parent_id = "MDLC_PT_sampling"

    def draw(self, context):
        s = context.scene.mdlc
        layout = self.layout
        layout.use_property_split = True
        layout.active = s.method != "EXACT"  # the cut settings of MDLC and Lightcuts
        layout.prop(s, "error_ratio")
        layout.prop(s, "error_floor")
        layout.prop(s, "max_cut")


class MDLC_PT_sampling_lights(_MDLCPanel, bpy.types.Panel):
    bl_label = "Light Points"
    bl_parent_id = "MDLC_PT_sampling"

    def draw(self, context):
        s = context.scene.mdlc
        col = self.layout.column()
        col.use_property_split = True
        col.prop(s, "area_light_samples", text="Area")
        col.prop(s, "sphere_light_samples", text="Sphere")
        col.prop(s, "sun_samples", text="Sun")
        col.prop(s, "emission_samples", text="Emission")
        col.prop(s, "world_samples", text="World")
        col.prop(s, "camera_importance")


class MDLC_PT_sampling_indirect(_MDLCPanel, bpy.types.Panel):
    bl_label = "Indirect Light"
    bl_parent_id = "MDLC_PT_sampling"

    def draw(self, context):
        s = context.scene.mdlc
        col = self.layout.column()
        col.use_property_split = True
        col.prop(s, "indirect_paths", text="Paths")
        sub = col.column()
        sub.active = s.indirect_paths > 0
        sub.prop(s, "indirect_bounces", text="Bounces")
        sub.prop(s, "indirect_clamp", text="Clamp")
        sub.prop(s, "indirect_compensation", text="Compensate Clamp")


class MDLC_PT_pixel_filter(_MDLCPanel, bpy.types.Panel):
    bl_label = "Pixel Filter"
    bl_parent_id = "MDLC_PT_sampling"

    @classmethod
    def poll(cls, context):
        cycles = getattr(context.scene, "cycles", None)
        return super().poll(context) and hasattr(cycles, "pixel_filter_type")

    def draw(self, context):
        cycles = context.scene.cycles
        col = self.layout.column()
        col.use_property_split = True
        col.prop(cycles, "pixel_filter_type", text="Type")
        col.prop(cycles, "filter_width", text="Width")


class MDLC_LIGHT_PT_light(_MDLCPanel, bpy.types.Panel):
    """The light settings MDLC reads (Cycles' light panel also shows its own
    bounce, shadow and sampling options, which MDLC ignores)."""
    bl_label = "Light"
    bl_context = "data"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.light is not None

    def draw(self, context):
        light = context.light
        layout = self.layout
        layout.row().prop(light, "type", expand=True)
        layout.use_property_split = True
        col = layout.column()
        col.prop(light, "color")
        if hasattr(light, "use_temperature"):  # Blender 4.4 and newer
            row = col.row(heading="Temperature")
            row.prop(light, "use_temperature", text="")
            sub = row.row()
            sub.active = light.use_temperature
            sub.prop(light, "temperature", text="")
        col.prop(light, "energy")
        if hasattr(light, "exposure"):
            col.prop(light, "exposure")
        if light.type in {"POINT", "SPOT"}:
            col.prop(light, "use_soft_falloff")
            col.prop(light, "shadow_soft_size", text="Radius")
        elif light.type == "SUN":
            col.prop(light, "angle")
        elif light.type == "AREA":
            col.prop(light, "shape")
            sub = col.column(align=True)
            if light.shape in {"SQUARE", "DISK"}:
                sub.prop(light, "size")
            else:
                sub.prop(light, "size", text="Size X")
                sub.prop(light, "size_y", text="Y")
            col.prop(light, "spread")
        if hasattr(light, "normalize") and light.type in {"POINT", "SPOT", "AREA"}:
            col.prop(light, "normalize")
        if light.type == "SPOT":
            col.separator()
            col.prop(light, "spot_size", text="Spot Size")
            col.prop(light, "spot_blend", text="Blend", slider=True)
            col.prop(light, "show_cone")


class MDLC_PT_passes(_MDLCPanel, bpy.types.Panel):
    bl_label = "Passes"
    bl_context = "view_layer"

    def draw(self, context):
        vl = context.view_layer
        layout = self.layout
        layout.use_property_split = True
        col = layout.column(heading="Data")
        col.prop(vl, "use_pass_combined")
        col.prop(vl, "use_pass_z")
        col.prop(vl, "use_pass_normal")
        for heading in ("Diffuse", "Glossy", "Transmission"):  # as Cycles lays them out
            col = layout.column(heading=heading, align=True)
            for part in ("Direct", "Indirect", "Color"):
                col.prop(vl, f"use_pass_{heading.lower()}_{part.lower()}", text=part)
        if getattr(vl, "cycles", None) is not None:  # Cycles keeps the volume passes' flags
            col = layout.column(heading="Volume", align=True)
            col.prop(vl.cycles, "use_pass_volume_direct", text="Direct")
            col.prop(vl.cycles, "use_pass_volume_indirect", text="Indirect")
        col = layout.column(heading="Other", align=True)
        col.prop(vl, "use_pass_emit", text="Emission")
        col.prop(vl, "use_pass_environment")
        col = layout.column(heading="Lightcuts")
        col.prop(vl.mdlc, "use_pass_gather_points")
        col.prop(vl.mdlc, "use_pass_cut_size")
        col.prop(vl.mdlc, "use_pass_shadow_rays")
        col.prop(vl.mdlc, "use_pass_error_bound")


class MDLC_PT_passes_light_groups(_MDLCPanel, bpy.types.Panel):
    """The view layer's light groups: one Combined_<name> pass each."""
    bl_label = "Light Groups"
    bl_context = "view_layer"
    bl_parent_id = "MDLC_PT_passes"

    def draw(self, context):
        vl = context.view_layer
        row = self.layout.row()
        row.template_list("UI_UL_list", "lightgroups", vl, "lightgroups", vl,
                          "active_lightgroup_index", rows=3)
        col = row.column(align=True)
        col.operator("scene.view_layer_add_lightgroup", icon="ADD", text="")
        col.operator("scene.view_layer_remove_lightgroup", icon="REMOVE", text="")


def _draw_light_group(layout, owner, view_layer):
    """A light group field (suggesting the view layer's groups) with a
    button that adds the typed name as a group."""
    layout.use_property_split = True
    row = layout.row(align=True)
    row.prop_search(owner, "lightgroup", view_layer, "lightgroups", text="Light Group",
                    results_are_suggestions=True)
    sub = row.row(align=True)
    sub.enabled = bool(owner.lightgroup) and owner.lightgroup not in view_layer.lightgroups
    sub.operator("scene.view_layer_add_lightgroup", icon="ADD", text="").name = owner.lightgroup


class MDLC_OBJECT_PT_light_group(_MDLCPanel, bpy.types.Panel):
    """The light group of a light or an emissive object."""
    bl_label = "Light Group"
    bl_context = "object"

    @classmethod
    def poll(cls, context):
        ob = context.object
        return super().poll(context) and ob is not None and ob.type in {
            "LIGHT", "MESH", "CURVE", "SURFACE", "FONT", "META"}

    def draw(self, context):
        _draw_light_group(self.layout, context.object, context.view_layer)


class MDLC_WORLD_PT_light_group(_MDLCPanel, bpy.types.Panel):
    bl_label = "Light Group"
    bl_context = "world"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.world is not None

    def draw(self, context):
        _draw_light_group(self.layout, context.world, context.view_layer)


_classes = (MDLC_OT_sampling_preset, MDLC_PT_sampling, MDLC_PT_sampling_cuts,
            MDLC_PT_sampling_lights, MDLC_PT_sampling_indirect, MDLC_PT_pixel_filter,
            MDLC_LIGHT_PT_light, MDLC_PT_passes, MDLC_PT_passes_light_groups,
            MDLC_OBJECT_PT_light_group, MDLC_WORLD_PT_light_group)


# Blender's light panels that MDLC_LIGHT_PT_light replaces (shown together,
# the light type row appears twice).
_REPLACED = {"DATA_PT_light", "DATA_PT_spot", "DATA_PT_preview", "DATA_PT_falloff_curve",
             "NODE_DATA_PT_light", "NODE_DATA_PT_spot"}


def _borrowed_panels():
    for name in dir(bpy.types):
        cls = getattr(bpy.types, name)
        engines = getattr(cls, "COMPAT_ENGINES", None)
        if not isinstance(engines, set) or (name in _REPLACED and ENGINE not in engines):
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
        if p.__name__ in _MDLC_POLLS:
            _open_poll(p, _MDLC_POLLS[p.__name__])


def unregister():
    for p in list(_borrowed_panels()):
        p.COMPAT_ENGINES = set(p.COMPAT_ENGINES) - {ENGINE}
        _close_poll(p)
    for c in reversed(_classes):
        bpy.utils.unregister_class(c)
