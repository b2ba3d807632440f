"""Scene data model: plain numpy arrays, no Blender types.

Conventions used throughout the core:
- World space is Blender's: right-handed, +Z up, metres.
- Colours are scene-linear RGB (Blender's working space, linear Rec.709).
- Matrices are 4x4 float64, column vectors (p_world = M @ [p, 1]).
- Light powers are in Blender's units (watts; sun: irradiance in W/m^2);
  `mdlc_core.lights.scene_lights` turns them into light points.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
"""Rec.709 luminance weights of scene-linear RGB: power and error measures
that need one number per colour."""


@dataclass
class Mesh:
    """A triangle mesh in object space, exported once however often instanced.

    positions: (V, 3) float32 vertex positions.
    triangles: (T, 3) int32 vertex indices.
    corner_normals: (T, 3, 3) float32 shading normal at each triangle corner.
    uvs: (T, 3, 2) float32 texture coordinates per corner, or None.
    material_slots: (T,) int32 index into the instance's material table.
    attributes: named per-corner attributes (T, 3, width) float32 that
    shader programs read: "uv:NAME" (2), "color:NAME" (RGBA), "attr:NAME"
    (1 to 4), "tangent:NAME" (the UV map's MikkTSpace tangent, object
    space xyz and the bitangent sign). "uv:" and "color:" name the active
    render UV map and colour attribute; `uvs` is "uv:".
    texspace: (location (3,), size (3,)) of the mesh's texture space, for
    Generated coordinates; None: its bounding box.
    """
    name: str
    positions: np.ndarray
    triangles: np.ndarray
    corner_normals: np.ndarray
    material_slots: np.ndarray
    uvs: np.ndarray | None = None
    attributes: dict = field(default_factory=dict)
    texspace: tuple | None = None

    @property
    def triangle_count(self) -> int:
        return int(self.triangles.shape[0])


@dataclass
class Instance:
    """One placement of a mesh.

    matrix: 4x4 object-to-world transform.
    materials: (S,) int32 global material ids, one per material slot.
    visible_camera / visible_shadow: Blender's ray-visibility flags.
    holdout: eye rays hitting it give zero colour and zero alpha.
    shadow_terminator: Cycles' Shadow Terminator Geometry Offset (0: off),
    how far towards the light's horizon shadow rays of smooth-shaded
    triangles start from the round surface their normals describe.
    motion: (T, 4, 4) the transform at each of the scene's time instants,
    None for an instance that does not move (then `matrix` holds always).
    mesh_motion: (T,) the mesh (index into Scene.meshes) at each instant, for
    a deforming mesh (same triangles, moved vertices); None if it does not
    deform (then `mesh` holds always).
    lightgroup: the light group (Scene.light_groups) its emission counts in;
    "" for none.
    """
    mesh: int
    matrix: np.ndarray
    materials: np.ndarray
    name: str = ""
    visible_camera: bool = True
    visible_shadow: bool = True
    holdout: bool = False
    shadow_terminator: float = 0.1
    motion: np.ndarray | None = None
    mesh_motion: np.ndarray | None = None
    lightgroup: str = ""


@dataclass
class Texture:
    """An image texture: (H, W, 3) float32 scene-linear pixels, row 0 at the
    bottom (Blender's convention), sampled with repeat and bilinear filtering
    ('Linear' interpolation) or nearest ('Closest')."""
    name: str
    pixels: np.ndarray
    interpolation: str = "Linear"


@dataclass
class Material:
    """A Principled-style material: a Lambertian base under a GGX specular
    layer (dielectric, or metallic), optionally emissive.

    base_color: linear RGB reflectance, multiplied by `texture` when set.
    texture: index into Scene.textures, or -1.
    metallic: 0 dielectric .. 1 metal (specular colour = base colour, no diffuse).
    roughness: Principled roughness (GGX alpha = roughness^2).
    specular: the dielectric layer's reflectance at normal incidence (F0;
    0.04 for Principled's defaults, IOR 1.5 and Specular IOR Level 0.5;
    0 = pure Lambert), tinted by specular_tint (RGB).
    emission: emitted radiance, W/(m^2 sr) per RGB channel, from both sides
    (Cycles: colour x strength).
    transmission: Principled Transmission Weight; ior: the index of
    refraction of glass. With roughness under SHARP_ROUGHNESS a metal
    (metallic 1) is a perfect mirror and a transmissive one (transmission 1)
    clear glass tinted by base_color: eye rays continue through them.
    volume: the Medium (index into Scene.media) inside closed meshes of this
    material, -1 for none; surface: False for a material with a volume and
    no surface shader, whose triangles only bound the medium (rays pass
    through them).
    program: the material's node graph compiled (shading.program.
    ShaderProgram), which then defines the surface at every point; the
    fields above summarise it for what is decided per material (mirror,
    glass, whether any glossy lobe exists). None: the fields alone.
    """
    name: str
    base_color: np.ndarray = field(default_factory=lambda: np.full(3, 0.8, np.float32))
    texture: int = -1
    emission: np.ndarray = field(default_factory=lambda: np.zeros(3, np.float32))
    metallic: float = 0.0
    roughness: float = 0.5
    specular: float = 0.0
    specular_tint: np.ndarray = field(default_factory=lambda: np.ones(3, np.float32))
    transmission: float = 0.0
    ior: float = 1.5
    volume: int = -1
    surface: bool = True
    program: object = None


@dataclass
class DensityGrid:
    """Voxel densities of a heterogeneous medium (an OpenVDB grid): values
    (nx, ny, nz) float32, index order x, y, z; world_to_index (4, 4) maps
    world metres to voxel index coordinates, voxel (i, j, k) centred at
    integer coordinates (i, j, k) and filling +-0.5 around them (OpenVDB's
    convention, the grid's first active voxel at 0). Density 0 outside."""
    values: np.ndarray
    world_to_index: np.ndarray


@dataclass
class Medium:
    """A homogeneous participating medium (Cycles' Principled Volume,
    Volume Scatter, Volume Absorption), filling the inside of closed meshes
    whose material names it (Material.volume) or all space (Scene.world_medium).

    scattering, absorption: RGB coefficients sigma_s, sigma_a (1/m);
    anisotropy: Henyey-Greenstein g in (-1, 1) (0 isotropic, > 0 forward);
    emission: RGB radiance emitted per metre of path, W/(m^3 sr) (Cycles:
    Emission Strength x Emission Color); density: a DensityGrid the
    coefficients are multiplied by, None for a homogeneous medium (its
    meshes should then enclose the grid's voxels: volume.media.grid_box);
    emission_by_density: with a grid, whether emission is per unit density
    too (True) or emitted evenly wherever the density is above 0 (False,
    as Cycles' volume objects emit over their active voxels)."""
    name: str
    scattering: np.ndarray = field(default_factory=lambda: np.zeros(3))
    absorption: np.ndarray = field(default_factory=lambda: np.zeros(3))
    anisotropy: float = 0.0
    emission: np.ndarray = field(default_factory=lambda: np.zeros(3))
    density: DensityGrid | None = None
    emission_by_density: bool = True


@dataclass
class Light:
    """A Blender light in world space, before discretisation into points.

    kind: 'POINT', 'SPOT', 'AREA' or 'SUN'.
    color: linear RGB already multiplied by temperature tint and 2**exposure.
    power: watts (POINT, SPOT, AREA) or irradiance W/m^2 (SUN).
    matrix: 4x4 light-to-world transform; the light emits along local -Z.
    radius: sphere radius for POINT/SPOT (metres).
    spot_size: full cone angle (radians); spot_blend in [0, 1].
    shape: 'SQUARE', 'RECTANGLE', 'DISK' or 'ELLIPSE'; size, size_y are full
    extents in local units (before the matrix's scale).
    angle: SUN angular diameter (radians).
    spread: AREA emission spread (radians; pi is Lambertian).
    normalize: Cycles' `normalize` (power independent of the light's size).
    visible_camera: eye rays see the light's shape (area, sphere).
    soft_falloff: Cycles' `use_soft_falloff` for POINT/SPOT with a radius.
    motion: (T, 4, 4) light-to-world at each time instant, None if static.
    lightgroup: the light group (Scene.light_groups) its light counts in,
    direct and indirect; "" for none.
    """
    name: str
    kind: str
    color: np.ndarray
    power: float
    matrix: np.ndarray
    radius: float = 0.0
    spot_size: float = np.pi / 4
    spot_blend: float = 0.15
    shape: str = "SQUARE"
    size: float = 1.0
    size_y: float = 1.0
    angle: float = 0.0
    spread: float = np.pi
    normalize: bool = True
    visible_camera: bool = True
    soft_falloff: bool = True
    motion: np.ndarray | None = None
    lightgroup: str = ""


@dataclass
class Camera:
    """A camera reproducing Cycles' projection.

    matrix: 4x4 camera-to-world; the camera looks down local -Z, +Y is up.
    kind: 'PERSP' or 'ORTHO'.
    lens, sensor_width, sensor_height: millimetres; sensor_fit 'AUTO',
    'HORIZONTAL' or 'VERTICAL'; ortho_scale: world units across the fitted
    side; shift_x, shift_y: fractions of the larger (fitted) view dimension.
    width, height: full render resolution in pixels (after percentage);
    pixel_aspect_x/y: Blender's pixel aspect.
    clip_start, clip_end: metres along the view ray.
    Depth of field (perspective only; Cycles' thin lens): aperture_radius
    (m, 0 = pinhole), focus_distance (m along the view axis),
    aperture_blades (0 = round, else a regular polygon), aperture_rotation
    (radians), aperture_ratio (anamorphic: the lens is 1/ratio as wide).
    motion: (T, 4, 4) camera-to-world at each time instant, None if static.
    lens_motion: (T,) focal length (mm) at each time instant of a
    perspective camera that zooms during the shutter, None if constant.
    """
    matrix: np.ndarray
    width: int
    height: int
    kind: str = "PERSP"
    lens: float = 50.0
    sensor_width: float = 36.0
    sensor_height: float = 24.0
    sensor_fit: str = "AUTO"
    ortho_scale: float = 6.0
    shift_x: float = 0.0
    shift_y: float = 0.0
    pixel_aspect_x: float = 1.0
    pixel_aspect_y: float = 1.0
    clip_start: float = 0.1
    clip_end: float = 1000.0
    aperture_radius: float = 0.0
    focus_distance: float = 10.0
    aperture_blades: int = 0
    aperture_rotation: float = 0.0
    aperture_ratio: float = 1.0
    motion: np.ndarray | None = None
    lens_motion: np.ndarray | None = None

    @property
    def has_lens(self) -> bool:
        return self.kind == "PERSP" and self.aperture_radius > 0


@dataclass
class Scene:
    """Everything the core renders. Built by the Blender exporter or by tests."""
    camera: Camera
    meshes: list[Mesh] = field(default_factory=list)
    instances: list[Instance] = field(default_factory=list)
    materials: list[Material] = field(default_factory=list)
    textures: list[Texture] = field(default_factory=list)
    lights: list[Light] = field(default_factory=list)
    film_transparent: bool = False
    world_color: np.ndarray = field(default_factory=lambda: np.zeros(3))
    """Radiance of the world background, W/(m^2 sr) per RGB channel, times
    `world_texture` (an equirectangular environment map) when set: it lights
    the scene from every direction and is what eye rays that miss see (unless
    the film is transparent)."""
    world_texture: Texture | None = None
    time_instants: int = 1
    """T: the shutter is discretised into T instants; eye samples are
    spread over them, and whatever has `motion` takes its instant's
    transform. 1 for a still frame."""
    light_groups: list[str] = field(default_factory=list)
    """Names of the light groups whose contributions are rendered apart
    (RenderOutput.light_groups, in this order): the light of each light,
    emissive instance and the world, direct and indirect, seen directly
    or lit by, counts in its own group (`lightgroup`) if that is listed."""
    world_lightgroup: str = ""
    media: list[Medium] = field(default_factory=list)
    world_medium: int = -1
    """The Medium (index into media) filling all space (the World's Volume
    output), -1 for none: it attenuates everything, the background and sun
    light completely (rays to infinity), as in Cycles."""

    def group_index(self, name: str) -> int:
        """Index of a light group in light_groups, -1 for none or unlisted."""
        return self.light_groups.index(name) if name and name in self.light_groups else -1

    @property
    def triangle_count(self) -> int:
        return sum(self.meshes[i.mesh].triangle_count for i in self.instances)


def at_instants(item):
    """(time instant, item as it is then) pairs for an Instance or Light:
    [(-1, item)] when it neither moves nor deforms, else one per instant
    with `matrix` (and an Instance's `mesh`) as they are then, and no
    motion."""
    meshes = getattr(item, "mesh_motion", None)
    if item.motion is None and meshes is None:
        return [(-1, item)]
    count = len(item.motion) if item.motion is not None else len(meshes)
    out = []
    for t in range(count):
        now = {"motion": None}
        if item.motion is not None:
            now["matrix"] = np.asarray(item.motion[t], np.float64)
        if meshes is not None:
            now.update(mesh=int(meshes[t]), mesh_motion=None)
        out.append((t, replace(item, **now)))
    return out
