"""Small analytic scenes built with mdlc_core only (no Blender)."""
import numpy as np

import mdlc_core as m


def plane(size=10.0, z=0.0, name="floor"):
    s = size / 2
    p = np.array([[-s, -s, z], [s, -s, z], [s, s, z], [-s, s, z]], np.float32)
    t = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    n = np.tile(np.array([0, 0, 1], np.float32), (2, 3, 1))
    return m.Mesh(name, p, t, n, np.zeros(2, np.int32))


def translate(x, y, z):
    mat = np.eye(4)
    mat[:3, 3] = (x, y, z)
    return mat


def floor_scene(albedo=0.5, width=16, height=16, ortho_scale=0.2):
    """An orthographic camera 10 m above a floor of the given albedo: pixel
    (i, j) sees the floor point at raster-mapped (x, y)."""
    cam = m.Camera(matrix=translate(0, 0, 10), width=width, height=height, kind="ORTHO",
                   ortho_scale=ortho_scale)
    sc = m.Scene(camera=cam)
    sc.meshes.append(plane(40.0))
    sc.instances.append(m.Instance(0, np.eye(4), np.array([0])))
    sc.materials.append(m.Material("grey", np.full(3, albedo, np.float32)))
    return sc


def centre(out, k=2):
    """Mean RGB of the central k x k pixels."""
    h, w = out.combined.shape[:2]
    return out.combined[h // 2 - k // 2:h // 2 + k // 2, w // 2 - k // 2:w // 2 + k // 2, :3].mean((0, 1))
