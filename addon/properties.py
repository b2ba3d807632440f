"""Render settings stored on the scene as `scene.mdlc`."""
import bpy
from bpy.props import EnumProperty, IntProperty, PointerProperty


class MDLCSceneSettings(bpy.types.PropertyGroup):
    method: EnumProperty(
        name="Method",
        items=[("EXACT", "Exact", "Sum every light point for every gather point "
                "(reference; cost grows with lights x samples)")],
        default="EXACT")
    pixel_samples: IntProperty(
        name="Pixel Samples", default=16, min=1, soft_max=256,
        description="Eye rays per pixel, spread over the pixel filter")
    area_light_samples: IntProperty(
        name="Area Light Points", default=64, min=1, soft_max=1024,
        description="Light points each area light is split into")
    sphere_light_samples: IntProperty(
        name="Sphere Light Points", default=16, min=1, soft_max=256,
        description="Light points each point or spot light with a radius is split into")
    sun_samples: IntProperty(
        name="Sun Points", default=16, min=1, soft_max=256,
        description="Directions each sun with an angle is split into")
    emission_samples: IntProperty(
        name="Emission Points", default=256, min=0, soft_max=16384,
        description="Light points shared by all emissive surfaces, in proportion to power")
    world_samples: IntProperty(
        name="World Directions", default=64, min=1, soft_max=4096,
        description="Directional light points a uniform world background becomes")
    seed: IntProperty(name="Seed", default=0, min=0,
                      description="Seed of the sample patterns")


def register():
    bpy.utils.register_class(MDLCSceneSettings)
    bpy.types.Scene.mdlc = PointerProperty(type=MDLCSceneSettings)


def unregister():
    del bpy.types.Scene.mdlc
    bpy.utils.unregister_class(MDLCSceneSettings)
