"""Participating media: volume gather points, transmittance on eye and
shadow rays, boundaries of closed meshes, against quadrature of the
single-scattering integral, exact transmittance, and the exact sum over
the same gather and light points."""
import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.passes import LIGHT_PASSES, light_pass_images
from mdlc_core.renderer.prepared import PreparedScene
from mdlc_core.volume.media import phase_ratio
from checks import assert_within_bound, luminance, relative_errors, render_pair
from scenes import box, centre, corner_scene, floor_scene, look_at, many_lights_scene, translate

LIGHT = np.array([0.0, 4.0, 1.0])  # 1 m above the camera ray, 4 m along it
POWER = 100.0


def ray_scene(fog: m.Medium, where="world"):
    """A tiny orthographic camera at the origin looking along +y, a point
    light at LIGHT and no surfaces; the medium fills all space ("world"),
    a closed box around camera and light ("box") or a slab y in [2, 6]
    ("slab")."""
    cam = m.Camera(matrix=look_at((0, 0, 0), (0, 1, 0)), width=4, height=4, kind="ORTHO",
                   ortho_scale=0.004, clip_start=1e-4, clip_end=1000.0)
    sc = m.Scene(camera=cam, media=[fog])
    sc.lights.append(m.Light("p", "POINT", np.ones(3), POWER, translate(*LIGHT)))
    if where == "world":
        sc.world_medium = 0
    else:
        lo, hi = ((-50, -1, -50), (50, 50, 50)) if where == "box" else ((-50, 2, -50), (50, 6, 50))
        sc.meshes.append(box(lo, hi, "fog"))
        sc.materials.append(m.Material("fog", volume=0, surface=False))
        sc.instances.append(m.Instance(0, np.eye(4), np.array([0])))
    return sc


def single_scattering(fog: m.Medium, t0=0.0, t1=200.0, n=400001):
    """The radiance (grey) the camera ray gathers from the point light,
    by the trapezoid rule over t in [t0, t1] where the medium is, for a
    medium holding the light and the ray over [t0, t1] (camera outside it
    before t0)."""
    sigma_s = float(np.mean(fog.scattering))
    sigma_t = sigma_s + float(np.mean(fog.absorption))
    t = np.linspace(t0, t1, n)
    to_light = LIGHT[None, :] - np.c_[np.zeros(n), t, np.zeros(n)]
    r = np.linalg.norm(to_light, axis=1)
    cos = to_light[:, 1] / r  # between the ray's direction (+y) and the light
    phase = np.array([phase_ratio(c, fog.anisotropy) for c in cos]) / (4 * np.pi)
    f = sigma_s * phase * (POWER / (4 * np.pi)) / r ** 2 * np.exp(-sigma_t * (t - t0 + r))
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))


def fog(g=0.0, s=0.2, a=0.05):
    return m.Medium("fog", scattering=np.full(3, s), absorption=np.full(3, a), anisotropy=g)


def centre_value(out):
    return float(out.combined[1:3, 1:3, :3].mean())


@pytest.mark.parametrize("g", [0.0, 0.6, -0.4])
def test_single_scattering_matches_quadrature(g):
    """World fog lit by a point light: the volume gather points' sum is the
    single-scattering integral (HG phase, transmittance to the eye and to
    the light) within 2%; a forward-scattering medium looking past the
    light is brighter than an isotropic one."""
    medium = fog(g)
    out = m.render(ray_scene(medium), m.RenderSettings(method="EXACT", eye_samples=64,
                                                       volume_samples=16))
    expected = single_scattering(medium)
    assert abs(centre_value(out) / expected - 1) < 0.02, (centre_value(out), expected)
    assert np.isfinite(out.combined).all() and not out.stats.nonfinite


def test_media_in_closed_meshes():
    """A closed box of fog around camera and light renders as the same fog
    filling the world (the walk finds the camera and shadow rays inside
    it); a slab the camera looks into matches quadrature over the slab."""
    medium = fog(0.3)
    settings = m.RenderSettings(method="EXACT", eye_samples=64, volume_samples=16)
    world = centre_value(m.render(ray_scene(medium, "world"), settings))
    boxed = centre_value(m.render(ray_scene(medium, "box"), settings))
    assert abs(boxed / world - 1) < 1e-3, (boxed, world)
    slab = centre_value(m.render(ray_scene(medium, "slab"), settings))
    expected = single_scattering(medium, 2.0, 6.0)
    assert abs(slab / expected - 1) < 0.02, (slab, expected)


def test_absorbing_slab_attenuates_eye_and_shadow_rays():
    """A floor under the sun seen through an absorbing slab 1 m thick: both
    the eye ray and the shadow ray cross it, so each channel is the bare
    floor's times exp(-2 sigma_a); no volume points (nothing scatters)."""
    def scene(slab):
        sc = floor_scene(width=8, height=8)
        sc.lights.append(m.Light("sun", "SUN", np.ones(3), 3.0, np.eye(4)))
        if slab:
            sc.media.append(m.Medium("ink", absorption=np.array([0.5, 1.0, 2.0])))
            sc.materials.append(m.Material("ink", volume=0, surface=False))
            sc.meshes.append(box((-30, -30, 2), (30, 30, 3), "slab"))
            sc.instances.append(m.Instance(1, np.eye(4), np.array([1])))
        return sc
    settings = m.RenderSettings(method="EXACT", eye_samples=4)
    bare, inked = (m.render(scene(s), settings) for s in (False, True))
    ratio = inked.combined[..., :3].astype(np.float64) / bare.combined[..., :3]
    assert np.allclose(ratio, np.exp(-2 * np.array([0.5, 1.0, 2.0])), rtol=1e-4)
    assert inked.stats.gather_points == bare.stats.gather_points


def fog_corner(g=0.0, lights=0):
    """The corner scene in a box of fog (its spot light draws a shaft),
    with `lights` more point lights scattered in the fog."""
    sc = corner_scene()
    sc.media.append(fog(g, 0.25, 0.05))
    sc.materials.append(m.Material("fog", volume=0, surface=False))
    sc.meshes.append(box((-2.9, -2.9, 0.001), (2.9, 0.99, 2.9), "fogbox"))
    sc.instances.append(m.Instance(len(sc.meshes) - 1, np.eye(4),
                                   np.array([len(sc.materials) - 1])))
    rng = np.random.default_rng(3)
    pos = np.c_[rng.uniform(-2.5, 2.5, (lights, 2)), rng.uniform(0.3, 2.5, lights)]
    for i in range(lights):
        sc.lights.append(m.Light(f"p{i}", "POINT", rng.uniform(0.3, 1, 3), 300.0 / lights,
                                 translate(*pos[i])))
    return sc


@pytest.mark.parametrize("g, lights", [(0.0, 0), (0.6, 0), (0.0, 600)])
def test_mdlc_in_fog_against_exact(g, lights):
    """The acceptance criterion in fog (a spot light's shaft; an anisotropic
    medium, g = 0.6; a volume lit by 600 lights): 99% of pixels within 2 x
    error_ratio of the exact sum over the same gather and light points, and
    every pixel within its error bound."""
    cut, exact = render_pair(fog_corner(g, lights), "MDLC", 8)
    err = relative_errors(cut, exact)
    assert len(err) > 0.9 * 24 * 18
    assert np.quantile(err, 0.99) <= 2 * 0.02, np.quantile(err, 0.99)
    assert_within_bound(cut, exact)
    assert cut.stats.gather_points > 3 * 8 * 24 * 18  # volume points: K = 8 per eye segment


def test_scene_without_media_pays_nothing():
    """No medium: no media tracer, no volume points, no walks."""
    sc = many_lights_scene(50, 8, 6)
    p = PreparedScene(sc, m.RenderSettings())
    assert p.media is None
    out = m.render(sc, m.RenderSettings(eye_samples=4))
    assert out.gather_points.max() <= 4
    # A medium nothing holds (no world medium, no material uses it) is none either.
    sc.media.append(fog())
    assert PreparedScene(sc, m.RenderSettings()).media is None


def test_volume_light_passes():
    """Light the fog scatters to the eye is Volume Direct (Volume Indirect
    without VPLs is 0); the passes and Emission add up to Combined, and
    the surfaces' passes keep their light."""
    out = m.render(fog_corner(), m.RenderSettings(method="EXACT", eye_samples=4,
                                                  light_passes=True))
    slot = {name: k for k, name in enumerate(LIGHT_PASSES)}
    total = out.light_passes.sum(axis=2) + out.emission + out.environment
    rgb = out.combined[..., :3]
    assert np.abs(total - rgb).max() <= 1e-3 * rgb.mean()
    volume = out.light_passes[..., slot["volume_direct"], :].mean()
    assert volume > 0.1 * rgb.mean()
    assert out.light_passes[..., slot["volume_indirect"], :].max() == 0.0
    assert out.light_passes[..., slot["diffuse_direct"], :].mean() > 0.1 * rgb.mean()
    images = light_pass_images(out)
    assert np.array_equal(images["volume_direct"], out.light_passes[..., slot["volume_direct"], :])


def dense_or_thin(density, width=12, height=9):
    """The corner scene with a fog box of the given density around the
    pillar (camera outside it, the spot light inside it)."""
    sc = corner_scene()
    sc.camera.width, sc.camera.height = width, height
    sc.media.append(fog(0.0, density, 0.1 * density))
    sc.materials.append(m.Material("fog", volume=0, surface=False))
    sc.meshes.append(box((-2.0, -1.0, 0.001), (1.5, 0.99, 2.9), "fogbox"))
    sc.instances.append(m.Instance(len(sc.meshes) - 1, np.eye(4),
                                   np.array([len(sc.materials) - 1])))
    return sc


def test_media_at_the_extremes_stay_finite():
    """A near-opaque medium (sigma_t 2.2e4 / m) hides what is behind it and
    is lit only at its skin; a very thin one (1e-7 / m) renders as no
    medium; non-finite coefficients count as none. Every pass finite."""
    settings = m.RenderSettings(method="EXACT", eye_samples=4)
    bare = m.render(corner_scene_small(), settings)
    thin = m.render(dense_or_thin(1e-7), settings)
    assert np.allclose(thin.combined, bare.combined, rtol=1e-4, atol=1e-6)
    dense = m.render(dense_or_thin(2e4), settings)
    for out in (thin, dense):
        assert np.isfinite(out.combined).all() and not out.stats.nonfinite
    # Behind the dense fog (the wall at the box's back) nothing gets through.
    assert luminance(dense).mean() < luminance(bare).mean()
    broken = dense_or_thin(1.0)
    broken.media[0].scattering = np.array([np.nan, np.inf, -1.0])
    out = m.render(broken, settings)
    assert np.isfinite(out.combined).all() and not out.stats.nonfinite


def corner_scene_small():
    sc = corner_scene()
    sc.camera.width, sc.camera.height = 12, 9
    return sc


def test_open_volume_mesh_renders_sane():
    """A medium bounded by an open mesh (a box without its top) renders
    finite and between no medium and the closed box (the walk never counts
    a medium below zero copies)."""
    settings = m.RenderSettings(method="EXACT", eye_samples=4)
    closed = dense_or_thin(0.5)
    opened = dense_or_thin(0.5)
    mesh = opened.meshes[-1]
    top = mesh.positions[mesh.triangles].mean(axis=1)[:, 2] > 2.8
    opened.meshes[-1] = m.Mesh("open", mesh.positions, mesh.triangles[~top],
                               mesh.corner_normals[~top], mesh.material_slots[~top])
    from mdlc_core.volume.media import is_closed
    assert is_closed(closed.meshes[-1]) and not is_closed(opened.meshes[-1])
    out = m.render(opened, settings)
    assert np.isfinite(out.combined).all() and not out.stats.nonfinite
    assert out.combined[..., :3].mean() > 0


def test_light_paths_scatter_in_media():
    """Light paths in fog leave volume VPLs: in an unbounded medium every
    path scatters, and the first scatterings carry the light's flux times
    the scattering albedo sigma_s / sigma_t (per channel), then the next
    ones that again; with surfaces, paths reach them attenuated and leave
    surface VPLs too. MDLC against the exact sum with them: 99% within 2
    x error_ratio."""
    from mdlc_core.lights.points import OMNI, ORIENTED, VPL_SOURCE
    from mdlc_core.settings import VPLSettings
    medium = m.Medium("fog", scattering=np.array([0.4, 0.3, 0.2]),
                      absorption=np.array([0.1, 0.2, 0.3]))
    sc = ray_scene(medium)
    sc.meshes.append(box((900, 900, 900), (901, 901, 901), "far"))  # VPLs need a scene box
    sc.materials.append(m.Material("grey"))
    sc.instances.append(m.Instance(0, np.eye(4), np.array([0])))
    paths = 4000
    settings = m.RenderSettings(indirect=VPLSettings(paths=paths, bounces=2, clamp=0.0))
    lights = PreparedScene(sc, settings).lights
    vpl = (lights.source == VPL_SOURCE) & (lights.kind == OMNI)
    assert vpl.sum() > 1.5 * paths
    first = np.nonzero(vpl)[0][:paths]
    flux = lights.intensity[first].sum(axis=0) * 4 * np.pi
    albedo = medium.scattering / (medium.scattering + medium.absorption)
    emitted = POWER  # the point light's flux, W (white)
    assert np.allclose(flux, emitted * albedo, rtol=1e-6), (flux, emitted * albedo)
    scene = fog_corner()
    settings = dict(indirect=VPLSettings(paths=600, bounces=3))
    cut, exact = render_pair(scene, "MDLC", 4, **settings)
    counted = PreparedScene(scene, m.RenderSettings(**settings)).lights
    kinds = counted.kind[counted.source == VPL_SOURCE]
    assert (kinds == OMNI).sum() > 100 and (kinds == ORIENTED).sum() > 100
    err = relative_errors(cut, exact)
    assert np.quantile(err, 0.99) <= 2 * 0.02, np.quantile(err, 0.99)
    assert_within_bound(cut, exact)


def test_segment_fates_are_unbiased():
    """Over light-path segments of length 3 m in a medium: the expected
    scattered flux factor is the integral of T sigma_s, sigma_s / sigma_t
    (1 - e^(-sigma_t L)), and the expected factor of reaching the end is
    e^(-sigma_t L), per channel (20,000 segments: within 2%)."""
    from mdlc_core.sampling import rng
    from mdlc_core.volume.paths import segment_fates
    medium = m.Medium("fog", scattering=np.array([0.4, 0.3, 0.2]),
                      absorption=np.array([0.1, 0.2, 0.3]))
    p = PreparedScene(ray_scene(medium), m.RenderSettings())
    n, length = 20000, 3.0
    direction = np.tile([0.0, 1.0, 0.0], (n, 1))
    fate = segment_fates(p.media, np.zeros((n, 3)), direction, np.full(n, length), None, rng(1))
    sigma_t = medium.scattering + medium.absorption
    scattered = (fate.scatter[:, None] * fate.scatter_factor).mean(axis=0)
    reached = (~fate.scatter[:, None] * fate.surface_factor).mean(axis=0)
    assert np.allclose(scattered, medium.scattering / sigma_t * -np.expm1(-sigma_t * length),
                       rtol=0.02)
    assert np.allclose(reached, np.exp(-sigma_t * length), rtol=0.02)
    assert np.all(fate.position[fate.scatter, 1] <= length)


def grid_over(lo, hi, values):
    """A DensityGrid of `values` (nx, ny, nz) whose voxels fill the box lo..hi."""
    values = np.asarray(values, np.float32)
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    size = (hi - lo) / values.shape  # voxel edge per axis
    to_index = np.eye(4)
    to_index[:3, :3] = np.diag(1.0 / size)
    to_index[:3, 3] = -lo / size - 0.5  # voxel 0's centre at lo + size / 2
    return m.DensityGrid(values, to_index)


def add_grid_medium(sc, medium, grid):
    """medium with density `grid` in sc, bounded by the grid's box."""
    from mdlc_core.volume.media import grid_box
    medium.density = grid
    sc.media.append(medium)
    sc.materials.append(m.Material(medium.name, volume=len(sc.media) - 1, surface=False))
    sc.meshes.append(grid_box(grid, medium.name))
    sc.instances.append(m.Instance(len(sc.meshes) - 1, np.eye(4),
                                   np.array([len(sc.materials) - 1])))


def test_uniform_grid_renders_as_its_homogeneous_medium():
    """A grid of density 1 everywhere, walked voxel by voxel, renders as the
    homogeneous medium filling the same box (the slab of ray_scene)."""
    medium = fog(0.3)
    settings = m.RenderSettings(method="EXACT", eye_samples=16, volume_samples=8)
    slab = centre_value(m.render(ray_scene(medium, "slab"), settings))
    sc = ray_scene(medium, "world")
    sc.media, sc.world_medium = [], -1
    add_grid_medium(sc, fog(0.3), grid_over((-50, 2, -50), (50, 6, 50), np.ones((5, 16, 5))))
    gridded = centre_value(m.render(sc, settings))
    assert abs(gridded / slab - 1) < 1e-4, (gridded, slab)


def test_grid_transmittance_is_exact():
    """An absorbing grid slab 1 m thick above a sunlit floor, its density
    changing from layer to layer (and twice as dense over x < 0): the
    floor seen through it is the bare floor times exp(-2 sigma_a x the sum
    of density x layer thickness) in each channel."""
    sigma_a = np.array([0.5, 1.0, 2.0])
    layers = np.array([0.2, 1.0, 0.0, 0.5, 0.3])
    values = np.ones((2, 1, 5)) * layers
    values[0] *= 2.0  # x < 0

    def scene(grid):
        sc = floor_scene(width=8, height=8)
        sc.lights.append(m.Light("sun", "SUN", np.ones(3), 3.0, np.eye(4)))
        if grid:
            add_grid_medium(sc, m.Medium("ink", absorption=sigma_a),
                            grid_over((-30, -30, 2), (30, 30, 3), values))
        return sc
    settings = m.RenderSettings(method="EXACT", eye_samples=4)
    bare, inked = (m.render(scene(s), settings) for s in (False, True))
    ratio = inked.combined[..., :3].astype(np.float64) / bare.combined[..., :3]
    thick = layers.sum() / len(layers)
    right = np.exp(-2 * sigma_a * thick)
    # x > 0 and x < 0, away from the two columns the pixel filter mixes
    assert np.allclose(ratio[:, 5:], right, rtol=1e-4)
    assert np.allclose(ratio[:, :3], np.exp(-2 * sigma_a * 2 * thick), rtol=1e-4)


def smoke(n=16, seed=0):
    """A smoke-like density: a few overlapping Gaussian puffs on an n^3 grid."""
    rng = np.random.default_rng(seed)
    x = (np.arange(n) + 0.5) / n
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    d = np.zeros((n, n, n))
    for _ in range(5):
        c, r = rng.uniform(0.3, 0.7, 3), rng.uniform(0.12, 0.25)
        d += np.exp(-((X - c[0]) ** 2 + (Y - c[1]) ** 2 + (Z - c[2]) ** 2) / (2 * r * r))
    return d / d.max()


@pytest.mark.parametrize("lights", [0, 400])
def test_mdlc_in_a_grid_against_exact(lights):
    """A heterogeneous grid (smoke) in the corner scene lit by its spot and
    area lights (and 400 point lights): 99% of pixels within 2 x
    error_ratio of the exact sum, every pixel within its bound."""
    sc = fog_corner(0.0, lights)
    sc.media, sc.materials = sc.media[:0], sc.materials[:-1]
    sc.meshes, sc.instances = sc.meshes[:-1], sc.instances[:-1]
    add_grid_medium(sc, fog(0.3, 3.0, 0.5), grid_over((-1.5, -1.5, 0.0), (0.5, 0.5, 2.0),
                                                       smoke()))
    cut, exact = render_pair(sc, "MDLC", 8)
    err = relative_errors(cut, exact)
    assert np.quantile(err, 0.99) <= 2 * 0.02, np.quantile(err, 0.99)
    assert_within_bound(cut, exact)
    assert cut.stats.gather_points > 24 * 18 * 8 * 1.5  # the smoke holds volume points


def test_pixels_are_grouped_by_gather_tree_size():
    """Pixels whose gather points differ by more than 4x in number get
    trees of their own size; pixels without gather points get none (a
    band of sky beside fog: their cut is empty)."""
    from mdlc_core.renderer.band import _size_classes
    slot = np.repeat([0, 2, 3, 4], [64, 1, 300, 60])  # pixel 1 has none
    classes = _size_classes(slot, 5)
    assert sorted(np.concatenate(classes).tolist()) == [0, 2, 3, 4]
    assert sorted(len(c) for c in classes) == [1, 1, 2]
    assert [len(c) for c in _size_classes(np.repeat([0, 1], [16, 60]), 2)] == [2]


def test_emissive_medium_lights_the_scene_and_is_seen():
    """A small box of glowing gas (emission 5 W/(m^3 sr), no extinction)
    2 m above a floor lights it as a point light of the same power (4 pi x
    emission x volume) within 1%, and the camera looking through the box
    sees emission x its thickness."""
    def scene(gas):
        sc = floor_scene(width=8, height=8, ortho_scale=0.1)
        if gas:
            sc.media.append(m.Medium("glow", emission=np.full(3, 5.0)))
            sc.materials.append(m.Material("glow", volume=0, surface=False))
            sc.meshes.append(box((-0.1, -0.1, 1.9), (0.1, 0.1, 2.1), "glow"))
            sc.instances.append(m.Instance(1, np.eye(4), np.array([1])))
        else:
            power = 4 * np.pi * 5.0 * 0.2 ** 3
            sc.lights.append(m.Light("p", "POINT", np.ones(3), power, translate(0, 0, 2.0)))
        return sc
    settings = m.RenderSettings(method="EXACT", eye_samples=4)
    gas, lamp = m.render(scene(True), settings), m.render(scene(False), settings)
    floor = 0.5 / np.pi * 5.0 * 0.2 ** 3 / 4.0  # albedo / pi x E, E = emission V / d^2
    seen = 5.0 * 0.2  # the camera looks down through the box
    assert abs(centre(lamp)[0] / floor - 1) < 0.01
    assert abs((centre(gas)[0] - seen) / floor - 1) < 0.01, (centre(gas), seen, floor)


@pytest.mark.parametrize("by_density", [True, False])
def test_grid_emission_by_density_or_even(by_density):
    """The glowing box of the test above as a grid of 4 layers of density
    0, 0.3, 1 and 0 (no extinction): per unit density, the camera sees
    emission x the summed density x layer thickness; emitting evenly
    (Medium.emission_by_density False, Cycles' volume objects), emission x
    the thickness of the layers above 0, and the floor is lit as by a point
    light of 4 pi x emission x their volume (within 1%)."""
    sc = floor_scene(width=8, height=8, ortho_scale=0.1)
    values = np.ones((2, 2, 4)) * np.array([0.0, 0.3, 1.0, 0.0])
    add_grid_medium(sc, m.Medium("glow", emission=np.full(3, 5.0),
                                 emission_by_density=by_density),
                    grid_over((-0.1, -0.1, 1.9), (0.1, 0.1, 2.1), values))
    out = m.render(sc, m.RenderSettings(method="EXACT", eye_samples=4))
    weight = values[0, 0] if by_density else (values[0, 0] > 0).astype(float)
    seen = 5.0 * weight.sum() * 0.05
    heights = np.array([1.925, 1.975, 2.025, 2.075])  # the layers' centres above the floor
    floor = 0.5 / np.pi * 5.0 * 0.2 * 0.2 * 0.05 * (weight / heights ** 2).sum()
    assert abs((centre(out)[0] - seen) / floor - 1) < 0.01, (centre(out), seen, floor)


def test_volume_vpls_emit_their_media_lobes():
    """In forward-scattering fog (g = 0.6) a path's first volume VPL emits
    the phase lobe about the direction the light came in (radially out of
    the point light), and a gather point ahead of it gets
    ((1 + g) / (1 - g))^3 = 64 times the light of one behind it."""
    from mdlc_core.cuts.arrays import gather_points, light_arrays
    from mdlc_core.cuts.pair_terms import pair_terms
    from mdlc_core.gather.points import ShadingPoints
    from mdlc_core.lights.points import OMNI, VPL_SOURCE
    from mdlc_core.settings import VPLSettings
    medium = fog(0.6)
    sc = ray_scene(medium)
    sc.meshes.append(box((900, 900, 900), (901, 901, 901), "far"))
    sc.materials.append(m.Material("grey"))
    sc.instances.append(m.Instance(0, np.eye(4), np.array([0])))
    lights = PreparedScene(sc, m.RenderSettings(indirect=VPLSettings(paths=500, bounces=1))).lights
    vpl = np.nonzero((lights.source == VPL_SOURCE) & (lights.kind == OMNI))[0]
    out = lights.position[vpl] - LIGHT
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    assert np.allclose(np.einsum("ij,ij->i", lights.normal[vpl], out), 1.0, atol=1e-6)
    assert np.allclose(lights.phase_g[vpl], 0.6)
    one = vpl[:1]
    p = lights.position[one[0]] + np.array([lights.normal[one[0]], -lights.normal[one[0]]])
    points = ShadingPoints(p, np.zeros((2, 3)), np.zeros((2, 3)), np.tile([0, 0, 1.0], (2, 1)),
                           np.ones(2), np.ones((2, 1, 3)), volume=np.ones(2, bool))
    sub = type(lights)(*(getattr(lights, f)[one] for f in lights.__dataclass_fields__))
    u, _, _ = pair_terms(gather_points(points), np.arange(2), light_arrays(sub),
                         np.zeros(2, np.int64), 1)
    assert u[0, 0] / u[1, 0] == pytest.approx(((1 + 0.6) / (1 - 0.6)) ** 3, rel=1e-9)
