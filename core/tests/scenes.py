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


def box(lo, hi, name="box"):
    """An axis-aligned box mesh from corner lo to corner hi (flat normals)."""
    lo, hi = np.asarray(lo, np.float32), np.asarray(hi, np.float32)
    corners = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], np.float32)
    p = lo + corners * (hi - lo)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))], np.int32)
    e1, e2 = p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]]
    n = np.cross(e1, e2)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return m.Mesh(name, p, tris, np.repeat(n[:, None], 3, axis=1).astype(np.float32),
                  np.zeros(len(tris), np.int32))


def look_at(eye, target, up=(0, 0, 1)):
    """Camera-to-world matrix looking from eye to target (camera -Z forward)."""
    eye, target, up = (np.asarray(v, np.float64) for v in (eye, target, up))
    f = target - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    mat = np.eye(4)
    mat[:3, 0], mat[:3, 1], mat[:3, 2], mat[:3, 3] = r, u, -f, eye
    return mat


def many_lights_scene(count, width=32, height=24, glossy=False, seed=0, low=0.5):
    """A floor with three boxes under `count` point lights of random colour
    scattered between heights `low` and 3 m, 1000 W in all, seen obliquely.
    glossy: the floor gets a GGX layer (F0 0.04, roughness 0.3) and one box
    is metal (roughness 0.4)."""
    rng = np.random.default_rng(seed)
    cam = m.Camera(matrix=look_at((0, -7, 5), (0, 0, 0)), width=width, height=height)
    sc = m.Scene(camera=cam)
    sc.meshes += [plane(20.0), box((-2, -1, 0), (-1, 0, 1.2)), box((0.5, -0.5, 0), (1.5, 1.5, 0.6)),
                  box((-0.5, 1.5, 0), (0.2, 2.2, 2.0))]
    floor = m.Material("floor", np.array([0.6, 0.55, 0.5], np.float32),
                       specular=0.04 if glossy else 0.0, roughness=0.3)
    metal = m.Material("metal", np.array([0.9, 0.7, 0.4], np.float32),
                       metallic=1.0 if glossy else 0.0, roughness=0.4)
    grey = m.Material("grey", np.full(3, 0.7, np.float32))
    sc.materials += [floor, metal, grey]
    for mesh, mat in ((0, 0), (1, 1), (2, 2), (3, 2)):
        sc.instances.append(m.Instance(mesh, np.eye(4), np.array([mat])))
    pos = np.c_[rng.uniform(-5, 5, (count, 2)), rng.uniform(low, 3.0, count)]
    color = rng.uniform(0.2, 1.0, (count, 3))
    for i in range(count):
        sc.lights.append(m.Light(f"p{i}", "POINT", color[i], 1000.0 / count, translate(*pos[i])))
    return sc


def icosphere(subdivisions=4, radius=1.0, name="sphere"):
    """A triangulated sphere (outward geometric normals, smooth corner normals)."""
    t = (1.0 + 5.0 ** 0.5) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(p, np.float64) / np.linalg.norm(p) for p in v]
    faces = f
    for _ in range(subdivisions):
        cache, new = {}, []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                p = verts[a] + verts[b]
                verts.append(p / np.linalg.norm(p))
                cache[key] = len(verts) - 1
            return cache[key]
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    p = np.array(verts) * radius
    tris = np.array(faces, np.int32)
    n = (p / radius)[tris].astype(np.float32)
    return m.Mesh(name, p.astype(np.float32), tris, n, np.zeros(len(tris), np.int32))


def integrating_sphere(albedo=0.5, power=100.0, width=12, height=12):
    """A camera and a point light at the centre of a closed diffuse sphere
    of radius 1: every diffuse bounce spreads light uniformly over the
    inside, so bounce k adds albedo^k times the direct irradiance."""
    cam = m.Camera(matrix=np.eye(4), width=width, height=height, lens=30.0)
    sc = m.Scene(camera=cam)
    sc.meshes.append(icosphere(4))
    sc.instances.append(m.Instance(0, np.eye(4), np.array([0])))
    sc.materials.append(m.Material("wall", np.full(3, albedo, np.float32)))
    sc.lights.append(m.Light("p", "POINT", np.ones(3), power, translate(0.0, 0.0, 0.0)))
    return sc


def corner_scene():
    """A floor meeting a wall, seen into the corner; a point light 1 mm
    from the wall, a bright spot on one side and a dark, shadowed side."""
    cam = m.Camera(matrix=look_at((2.5, -3.0, 1.5), (0, 0.5, 0.3)), width=24, height=18)
    sc = m.Scene(camera=cam)
    sc.meshes += [box((-3, -3, -1), (3, 3, 0), "floor"), box((-3, 1, 0), (3, 1.2, 3), "wall"),
                  box((0.2, -0.5, 0), (1.2, 0.5, 1.5), "pillar")]
    sc.materials.append(m.Material("white", np.full(3, 0.8, np.float32)))
    for i in range(3):
        sc.instances.append(m.Instance(i, np.eye(4), np.array([0])))
    sc.lights.append(m.Light("touch", "POINT", np.ones(3), 50.0, translate(-0.5, 0.999, 0.5)))
    sc.lights.append(m.Light("bright", "SPOT", np.ones(3), 2000.0, translate(-1.5, -0.5, 2.5),
                             spot_size=0.5, spot_blend=0.0))
    sc.lights.append(m.Light("panel", "AREA", np.ones(3), 5.0, translate(1.5, -1.0, 2.8),
                             size=0.6))
    return sc


def add_glowing_box(sc, lightgroup=""):
    """A small box on the corner scene's floor, glowing warm white
    (radiance (2, 1.5, 1)) with a material of its own, in `lightgroup`."""
    sc.materials.append(m.Material("glow", np.zeros(3, np.float32),
                                   emission=np.array([2.0, 1.5, 1.0], np.float32)))
    sc.meshes.append(box((-1.6, -0.6, 0.0), (-1.2, -0.2, 0.4), "glow"))
    sc.instances.append(m.Instance(len(sc.meshes) - 1, np.eye(4),
                                   np.array([len(sc.materials) - 1]), lightgroup=lightgroup))


def window_room(sun=True, width=24, height=18):
    """A closed 4 x 3 x 2.5 m room of 0.2 m walls (albedo 0.7), a 1.2 x 0.8 m
    window in its +Y wall, seen from inside: lit by a sun shining in through
    the window (3 W/m^2, from +Y and 45 degrees up) or by a uniform white
    world. Most light paths end on the outside of the walls."""
    cam = m.Camera(matrix=look_at((-1.6, -1.2, 1.4), (0.5, 1.5, 0.8)), width=width,
                   height=height, lens=20.0)
    sc = m.Scene(camera=cam)
    t = 0.2
    boxes = [((-2 - t, -1.5 - t, -t), (2 + t, 1.5 + t, 0)), ((-2 - t, -1.5 - t, 2.5), (2 + t, 1.5 + t, 2.5 + t)),
             ((-2 - t, -1.5, 0), (-2, 1.5, 2.5)), ((2, -1.5, 0), (2 + t, 1.5, 2.5)),
             ((-2, -1.5 - t, 0), (2, -1.5, 2.5)),
             ((-2, 1.5, 0), (-0.6, 1.5 + t, 2.5)), ((0.6, 1.5, 0), (2, 1.5 + t, 2.5)),
             ((-0.6, 1.5, 0), (0.6, 1.5 + t, 1.0)), ((-0.6, 1.5, 1.8), (0.6, 1.5 + t, 2.5))]
    sc.meshes += [box(lo, hi, f"wall{i}") for i, (lo, hi) in enumerate(boxes)]
    sc.materials.append(m.Material("white", np.full(3, 0.7, np.float32)))
    for i in range(len(boxes)):
        sc.instances.append(m.Instance(i, np.eye(4), np.array([0])))
    if sun:
        toward = look_at((0, 0, 0), (0, -1, -1))
        sc.lights.append(m.Light("sun", "SUN", np.ones(3), 3.0, toward, angle=0.0))
    else:
        sc.world_color = np.ones(3)
    return sc
