"""Render settings stored on the scene as `scene.mdlc`."""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty


#: Preview quality: a looser error ratio, fewer eye samples, light points
#: and paths. The Preview sampling preset sets these; the rendered viewport
#: and material previews render with them (or the scene's own settings
#: where those are cheaper).
PREVIEW = dict(error_ratio=0.05, eye_samples=4, area_light_samples=16, sphere_light_samples=8,
               sun_samples=8, emission_samples=256, world_samples=256, indirect_paths=10000,
               edge_samples=16)


class MDLCSceneSettings(bpy.types.PropertyGroup):
    method: EnumProperty(
        name="Method",
        items=[("MDLC", "Multidimensional Lightcuts", "One cut per pixel through the product "
                "of its gather points (pixel area, lens, time) and the light points, refined "
                "until each cluster pair's error bound is under the error ratio"),
               ("LIGHTCUTS", "Lightcuts", "A cut through the light tree per gather point "
                "(eye sample), refined until each cluster's error bound is under the error "
                "ratio"),
               ("EXACT", "Exact", "Sum every light point for every gather point "
                "(reference; cost grows with lights x samples)")],
        default="MDLC")
    error_ratio: FloatProperty(
        name="Error Ratio", default=0.02, min=1e-4, max=1.0, soft_max=0.2, precision=3,
        description="Largest error bound a cluster pair may have, relative to the "
                    "pixel's total (2% is below what the eye sees)")
    error_floor: FloatProperty(
        name="Black Level", default=1e-3, min=0.0, soft_max=0.1, precision=4,
        description="Radiance under which errors are judged against this level instead "
                    "of the pixel's own brightness, so dark areas stay fast (1 = white)")
    max_cut: IntProperty(
        name="Max Cut", default=4000, min=1, soft_max=20000,
        description="Most cluster pairs summed per pixel (per eye sample for Lightcuts)")
    eye_samples: IntProperty(
        name="Eye Samples", default=16, min=1, soft_max=1024,
        description="Eye rays per pixel, spread over the pixel filter; each first hit is a "
                    "gather point. With MDLC the cost grows far slower than the samples")
    edge_samples: IntProperty(
        name="Edge Samples", default=128, min=0, soft_max=1024,
        description="Eye rays per pixel of a second pass over the pixels on high-contrast "
                    "edges (sun patches, window frames, silhouettes), whose first estimate "
                    "it replaces (no more than Eye Samples: no second pass)")
    volume_samples: IntProperty(
        name="Volume Samples", default=8, min=1, soft_max=64,
        description="Distances sampled along each eye ray through a volume; each is a "
                    "gather point lit like a surface. A pixel's eye samples share them out, "
                    "so a pixel gets eye samples x volume samples points in the volume")
    area_light_samples: IntProperty(
        name="Area Light Points", default=64, min=1, soft_max=1024,
        description="Light points the brightest area light is split into; dimmer ones "
                    "get a share in proportion to their power")
    sphere_light_samples: IntProperty(
        name="Sphere Light Points", default=16, min=1, soft_max=256,
        description="Light points the brightest point or spot light with a radius is split "
                    "into; dimmer ones get a share in proportion to their power")
    sun_samples: IntProperty(
        name="Sun Points", default=16, min=1, soft_max=256,
        description="Directions the brightest sun with an angle is split into; dimmer "
                    "ones get a share in proportion to their strength")
    emission_samples: IntProperty(
        name="Emission Points", default=4096, min=0, soft_max=65536,
        description="Light points shared by all emissive surfaces, in proportion to power")
    world_samples: IntProperty(
        name="World Directions", default=1024, min=1, soft_max=16384,
        description="Directional light points the world becomes, placed by brightness "
                    "for an environment map")
    indirect_paths: IntProperty(
        name="Indirect Paths", default=100000, min=0, soft_max=1000000,
        description="Light paths traced from the lights; every surface they hit becomes a "
                    "virtual point light carrying indirect light (0: direct light only)")
    indirect_bounces: IntProperty(
        name="Indirect Bounces", default=4, min=1, max=64,
        description="Most diffuse bounces of indirect light (as Cycles' Diffuse bounces)")
    indirect_clamp: FloatProperty(
        name="Indirect Clamp", default=0.02, min=0.0, max=1.0, precision=3,
        description="Distance under which a virtual point light stops brightening, as a "
                    "fraction of the scene's half-diagonal: larger removes bright blotches "
                    "near corners and darkens them slightly")
    indirect_compensation: BoolProperty(
        name="Compensate Clamp", default=True,
        description="Give back the light the clamp removes near corners: short rays from "
                    "the surfaces seen find what lies within the clamp distance, and their "
                    "light is added without the blotches (Kollig and Keller 2004)")
    camera_importance: BoolProperty(
        name="Where the Camera Looks", default=True,
        description="Place the world's directions and the virtual point lights by the light "
                    "the surfaces the camera sees receive from them (a room seen from "
                    "inside, lit through a window), tracing up to 16 times Indirect Paths "
                    "(4 million at most) to make up for the lights dropped; unbiased (Georgiev and Slusallek "
                    "2010). The viewport keeps them while its view moves")
    motion_instants: IntProperty(
        name="Motion Instants", default=8, min=2, max=64,
        description="Instants the shutter is split into when motion blur is on (placed "
                    "by the shutter curve); eye samples are spread over them")
    seed: IntProperty(name="Seed", default=0, min=0,
                      description="Seed of the sample patterns")
    use_denoising: BoolProperty(
        name="Denoise", default=False,
        description="Denoise the final render with OpenImageDenoise (shipped with Blender), "
                    "guided by the Diffuse Color and Normal passes; the image before "
                    "denoising stays available as the Noisy Image pass")
    use_viewport_denoising: BoolProperty(
        name="Denoise Viewport", default=False,
        description="Denoise the rendered viewport once it has refined (OpenImageDenoise)")
    preview_time_limit: FloatProperty(
        name="Viewport Time Limit", default=0.0, min=0.0, soft_max=600.0, unit="TIME_ABSOLUTE",
        description="Seconds after an edit at which the rendered viewport stops refining "
                    "and keeps its image (0: refine to preview quality)")


class MDLCViewLayerSettings(bpy.types.PropertyGroup):
    use_pass_gather_points: BoolProperty(
        name="Gather Points", default=False,
        description="Gather points (eye samples that hit a lit surface) of each pixel")
    use_pass_cut_size: BoolProperty(
        name="Cut Size", default=False,
        description="Cluster pairs summed for each pixel (all its gather points' cuts)")
    use_pass_shadow_rays: BoolProperty(
        name="Shadow Rays", default=False,
        description="Shadow rays traced for each pixel")
    use_pass_error_bound: BoolProperty(
        name="Error Bound", default=False,
        description="Bound of the pixel's cut error relative to its brightness")


def register():
    bpy.utils.register_class(MDLCSceneSettings)
    bpy.utils.register_class(MDLCViewLayerSettings)
    bpy.types.Scene.mdlc = PointerProperty(type=MDLCSceneSettings)
    bpy.types.ViewLayer.mdlc = PointerProperty(type=MDLCViewLayerSettings)


def unregister():
    del bpy.types.ViewLayer.mdlc
    del bpy.types.Scene.mdlc
    bpy.utils.unregister_class(MDLCViewLayerSettings)
    bpy.utils.unregister_class(MDLCSceneSettings)
