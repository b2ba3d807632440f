"""Eye-sample patterns (gather/eye.py): time instants stratified per pixel
and not paired with the sub-pixel positions the same way in every pixel;
light seeds of their own for every pixel and pass."""
import numpy as np

from mdlc_core.camera.pixel_filter import PixelFilter
from mdlc_core.gather.eye import light_seeds, pixel_sample_positions, time_samples


def test_time_instants_are_stratified_and_unpaired():
    spp, instants = 16, 8
    px, py = np.meshgrid(np.arange(40), np.arange(30))
    px, py = px.ravel(), py.ravel()
    when = time_samples(px, py, spp, instants, seed=3).reshape(-1, spp)
    # Every pixel sees every instant equally often (16 samples over 8 instants).
    counts = np.apply_along_axis(np.bincount, 1, when, minlength=instants)
    assert (counts == spp // instants).all()
    # Which instant the k-th sample gets varies from pixel to pixel: no
    # instant is tied to a sub-pixel position everywhere.
    x, y, _, _ = pixel_sample_positions(px, py, spp, PixelFilter("BOX", 1.0), seed=3)
    sub_x = (x - np.repeat(px, spp)).reshape(-1, spp)
    share_same = (when == when[0]).all(axis=0).mean()
    assert share_same < 0.2
    corr = np.corrcoef(sub_x.ravel(), when.ravel())[0, 1]
    assert abs(corr) < 0.05
    # Deterministic: the same pixels give the same instants in any order.
    again = time_samples(px[::-1], py[::-1], spp, instants, seed=3).reshape(-1, spp)[::-1]
    assert (again == when).all()


def test_pixel_samples_weigh_as_the_filter():
    """The weighted share of a pixel's samples beyond an offset equals the
    filter's integral there (samples drawn from a mixture of the filter and
    uniform, weighted by their ratio), weights sum to 1 per pixel, and the
    samples reach the support's edge."""
    spp = 64
    px, py = np.meshgrid(np.arange(20), np.arange(20))
    px, py = px.ravel(), py.ravel()
    for kind, width in (("BLACKMAN_HARRIS", 1.5), ("GAUSSIAN", 1.5), ("BOX", 1.0)):
        filt = PixelFilter(kind, width)
        x, y, slot, w = pixel_sample_positions(px, py, spp, filt, seed=5)
        assert np.allclose(np.bincount(slot, weights=w), 1.0) and (np.bincount(slot) == spp).all()
        half = filt.support / 2
        grid = np.linspace(-half, half, 20001)
        f = filt.profile(grid)
        for off in (x - np.repeat(px, spp) - 0.5, y - np.repeat(py, spp) - 0.5):
            assert np.abs(off).max() <= half + 1e-12 and np.abs(off).max() > 0.9 * half
            for d in (-0.6, -0.25, 0.0, 0.3, 0.7, 1.0):
                want = f[grid > d].sum() / f.sum()
                got = w[off > d].sum() / w.sum()
                assert abs(got - want) < 0.01, (kind, d, got, want)


def test_pixel_samples_are_stratified_along_each_axis():
    """A separable filter is sampled one axis at a time, so each axis alone
    must be stratified: with a box filter, every pixel's 64 samples put
    exactly one sample in each 1/64 strip of x and of y (a jittered 8x8
    grid puts 8 in each 1/8 strip and leaves most 1/64 strips empty), and
    2x2 blocks of 1/8 x 1/8 cells hold 4 samples each."""
    spp = 64
    px, py = np.meshgrid(np.arange(16), np.arange(12))
    px, py = px.ravel(), py.ravel()
    x, y, _, _ = pixel_sample_positions(px, py, spp, PixelFilter("BOX", 1.0), seed=2)
    ux = (x - np.repeat(px, spp)).reshape(-1, spp)
    uy = (y - np.repeat(py, spp)).reshape(-1, spp)
    for u in (ux, uy):
        strips = np.floor(u * spp).astype(int)
        assert (np.sort(strips, axis=1) == np.arange(spp)).all()
    cells = np.floor(ux * 4).astype(int) * 4 + np.floor(uy * 4).astype(int)
    assert (np.apply_along_axis(np.bincount, 1, cells, minlength=16) == 4).all()
    # Pixels differ (scrambled per pixel), and the pattern is the same in any order.
    assert len({tuple(np.round(r, 6)) for r in ux}) == len(px)
    x2, _, _, _ = pixel_sample_positions(px[::-1], py[::-1], spp, PixelFilter("BOX", 1.0), seed=2)
    assert (x2.reshape(-1, spp)[::-1] - np.repeat(px, spp).reshape(-1, spp) == ux).all()


def test_pixels_and_passes_draw_their_own_light_seeds():
    """Each pixel's cut draws its light representatives from its own seed
    (cuts/refine.py), and so does each pass over it (viewport passes, the
    edge pass): no two pixels or passes share one, the same pixel and pass
    always get the same, in any band."""
    spp = 16
    px, py = np.meshgrid(np.arange(64), np.arange(64))
    px, py = px.ravel(), py.ravel()
    first = light_seeds(px, py, seed=0)
    again = light_seeds(px, py, seed=1)
    assert (first >= 0).all() and (again >= 0).all()
    # The samples' ranges [seed, seed + spp) of every pixel and both passes are apart.
    starts = np.sort(np.concatenate([first, again]))
    assert np.diff(starts).min() >= spp
    assert (light_seeds(px[::-1], py[::-1], seed=0)[::-1] == first).all()
