"""Volume objects (OpenVDB files) and gas fluid domains -> a grid medium
bounded by the box of its voxels (mdlc_core.DensityGrid,
volume.media.grid_box).

Blender's VolumeGrid exposes no voxel values, so the object's file
(volume.filepath, or the frame's file of a sequence) is read with the
OpenVDB Python module Blender ships (`openvdb` from 4.4, `pyopenvdb`
before). The grid is the one the material's Principled Volume names as
Density Attribute ("density" by default; else the first float grid); its
medium is the material's volume (per unit density) times the grid, in the
object's transform. Its emission does not scale with density: as in
Cycles, it is even over the grid's voxels (MDLC: those of density above
0 in the box of the active ones; Cycles emits over its volume mesh, a
padded hull of the active voxels, so a sparse grid glows less in MDLC).
A temperature grid is not read (warned): blackbody emission takes the
Temperature input alone. What cannot be read is warned about and the object
is left out (rendered as empty space).
"""
from __future__ import annotations

import dataclasses
import os
import sys

import bpy
import numpy as np
from mdlc_core.scene import DensityGrid, Medium

from .report import Report


def _openvdb():
    """Blender's OpenVDB module, or None. Blender as a Python module (bpy)
    keeps it in its own site-packages, off sys.path: that folder is tried
    too."""
    for attempt in range(2):
        for name in ("openvdb", "pyopenvdb"):
            try:
                return __import__(name)
            except ImportError:
                continue
        if attempt == 0:
            local = bpy.utils.resource_path("LOCAL")
            version = f"python{sys.version_info.major}.{sys.version_info.minor}"
            for folder in (os.path.join(local, "python", "lib", version, "site-packages"),
                           os.path.join(local, "python", "lib", "site-packages")):
                if os.path.isdir(folder) and folder not in sys.path:
                    sys.path.append(folder)
    return None


def _principled(mat):
    """The material's first Principled Volume node, or None."""
    tree = mat.node_tree if mat is not None and mat.use_nodes else None
    return next((n for n in tree.nodes if n.type == "PRINCIPLED_VOLUME"), None) if tree else None


def _attribute(node, socket: str, default: str) -> str:
    """The grid name a Principled Volume's attribute socket holds."""
    attr = node.inputs.get(socket) if node is not None else None
    return str(attr.default_value) if attr is not None and attr.default_value else default


def voxel_centre_shift() -> float:
    """Where Cycles centres voxel ijk, in OpenVDB index units past ijk:
    1/2 up to Blender 5.0 (its dense texture of the active box spans the
    box's index corners, image_vdb.cpp), 0 in 5.3 (measured: a uniform
    glowing grid lines up with Cycles only so; 5.1 and 5.2 are taken to
    be as 5.3, unmeasured)."""
    return 0.5 if bpy.app.version < (5, 1, 0) else 0.0


def _index_to_world(transform, origin) -> np.ndarray:
    """The affine map (4, 4) from the array's index coordinates (voxel
    origin at `origin`, OpenVDB ijk) to the file's world space, voxels
    centred where Cycles samples them (voxel_centre_shift)."""
    corner = np.asarray(origin, np.float64) + voxel_centre_shift()
    p0 = np.array(transform.indexToWorld(tuple(corner)), np.float64)
    m = np.eye(4)
    for axis in range(3):
        step = corner.copy()
        step[axis] += 1.0
        m[:3, axis] = np.array(transform.indexToWorld(tuple(step)), np.float64) - p0
    m[:3, 3] = p0
    return m


def read_density(path: str, name: str, report: Report, owner: str):
    """(values (nx, ny, nz) float32, index_to_world (4, 4), the names of
    all the file's grids) of the float grid `name` of an OpenVDB file (else
    its first float grid), or None with a warning."""
    vdb = _openvdb()
    if vdb is None:
        report.warn(f"{owner}: this Blender has no OpenVDB Python module; the volume is "
                    "not rendered")
        return None
    if not os.path.isfile(path):
        report.warn(f"{owner}: its OpenVDB file {path!r} is missing; the volume is not "
                    "rendered")
        return None
    try:
        grids, _ = vdb.readAll(path)
    except Exception as error:  # a damaged or foreign file
        report.warn(f"{owner}: its OpenVDB file {path!r} could not be read ({error}); the "
                    "volume is not rendered")
        return None
    floats = [g for g in grids if type(g).__name__ in ("FloatGrid", "DoubleGrid")]
    grid = next((g for g in floats if g.name == name), floats[0] if floats else None)
    if grid is None:
        report.warn(f"{owner}: its OpenVDB file has no float grid; the volume is not rendered")
        return None
    if grid.name != name:
        report.warn(f"{owner}: its OpenVDB file has no grid {name!r}; grid {grid.name!r} is "
                    "used as density")
    lo, hi = grid.evalActiveVoxelBoundingBox()
    shape = tuple(int(h - l + 1) for l, h in zip(lo, hi))
    if min(shape) <= 0 or np.prod(shape) > 512 ** 3:
        report.warn(f"{owner}: its density grid is empty or larger than 512^3 voxels; the "
                    "volume is not rendered")
        return None
    values = np.zeros(shape, np.float32)
    grid.copyToArray(values, ijk=tuple(int(c) for c in lo))
    return values, _index_to_world(grid.transform, lo), {g.name for g in grids}


def export_volume_object(ob, matrix_world, materials, report: Report) -> Medium | None:
    """The grid Medium of a Volume object (its material's volume times its
    density grid, placed by matrix_world), None when it renders nothing."""
    owner = f"Volume '{ob.name}'"
    data = ob.data
    mat = data.materials[0] if len(data.materials) else None
    index = materials.material_id(mat) if mat is not None else -1
    base = materials.materials[index] if index >= 0 else None
    if base is None or base.volume < 0:
        report.warn(f"{owner}: it has no material with a volume; it is not rendered")
        return None
    path = getattr(data.grids, "frame_filepath", "") or data.filepath
    principled = _principled(mat)
    read = read_density(bpy.path.abspath(path), _attribute(principled, "Density Attribute",
                                                           "density"), report, owner)
    if read is None:
        return None
    values, index_to_world, names = read
    temperature = _attribute(principled, "Temperature Attribute", "temperature")
    blackbody = principled.inputs.get("Blackbody Intensity") if principled else None
    if blackbody is not None and blackbody.default_value > 0 and temperature in names:
        report.warn(f"{owner}: Cycles scales the blackbody temperature by its "
                    f"{temperature!r} grid; MDLC uses the Temperature input alone (glowing "
                    "evenly)")
    to_world = np.asarray(matrix_world, np.float64) @ index_to_world
    if not np.isfinite(to_world).all() or abs(np.linalg.det(to_world[:3, :3])) < 1e-30:
        report.warn(f"{owner}: its transform is degenerate; it is not rendered")
        return None
    medium = materials.media[base.volume]
    scale = 1.0
    if getattr(data.render, "space", "OBJECT") == "OBJECT":
        # Render > Space: Object keeps the look whatever the object's scale:
        # density and emission per metre shrink as the object grows.
        lengths = np.linalg.norm(np.asarray(matrix_world, np.float64)[:3, :3], axis=0)
        scale = 1.0 / max(float(lengths.mean()), 1e-30)
    values = values * np.float32(scale)
    return dataclasses.replace(medium, name=ob.name,
                               emission=np.asarray(medium.emission) * scale,
                               density=DensityGrid(values, np.linalg.inv(to_world)),
                               emission_by_density=False)


def fluid_domain(ob):
    """The gas fluid domain settings of a mesh object, or None."""
    for mod in getattr(ob, "modifiers", ()):
        if mod.type == "FLUID" and mod.fluid_type == "DOMAIN" and \
                mod.domain_settings.domain_type == "GAS":
            return mod.domain_settings
    return None


def domain_grid(density, resolution, bounds_lo, bounds_hi, matrix_world):
    """DensityGrid of a fluid domain's flat density (x fastest, as Mantaflow
    stores it) over the object-space box bounds_lo..bounds_hi, placed by
    matrix_world; None when the sizes disagree or nothing is there."""
    res = tuple(int(r) for r in resolution)
    values = np.asarray(density, np.float32)
    if min(res, default=0) <= 0 or values.size != int(np.prod(res)) or not values.any():
        return None
    values = values.reshape(res[2], res[1], res[0]).transpose(2, 1, 0)
    lo, hi = np.asarray(bounds_lo, np.float64), np.asarray(bounds_hi, np.float64)
    size = (hi - lo) / np.asarray(res, np.float64)
    to_object = np.eye(4)
    to_object[:3, :3] = np.diag(size)
    to_object[:3, 3] = lo + 0.5 * size  # voxel 0's centre
    to_world = np.asarray(matrix_world, np.float64) @ to_object
    if not np.isfinite(to_world).all() or abs(np.linalg.det(to_world[:3, :3])) < 1e-30:
        return None
    return DensityGrid(np.ascontiguousarray(values), np.linalg.inv(to_world))


def export_fluid_domain(ob, matrix_world, materials, report: Report) -> Medium | None:
    """The grid Medium of a gas fluid domain at the current frame (its
    material's volume times the simulated density over the domain's box),
    None (with a warning) when there is no density to render."""
    owner = f"Fluid domain '{ob.name}'"
    settings = fluid_domain(ob)
    mat = ob.active_material
    index = materials.material_id(mat) if mat is not None else -1
    base = materials.materials[index] if index >= 0 else None
    if base is None or base.volume < 0:
        report.warn(f"{owner}: it has no material with a volume; it is not rendered")
        return None
    if settings.use_adaptive_domain:
        report.warn(f"{owner}: adaptive domains are rendered over the whole domain box")
    corners = np.array([tuple(c) for c in ob.bound_box], np.float64)
    grid = domain_grid(settings.density_grid, settings.domain_resolution, corners.min(axis=0),
                       corners.max(axis=0), matrix_world)
    if grid is None:
        report.warn(f"{owner}: it holds no simulated smoke at this frame (bake or play the "
                    "simulation); it is not rendered")
        return None
    return dataclasses.replace(materials.media[base.volume], name=ob.name, density=grid)
