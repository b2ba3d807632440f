"""The comparison picture of the benchmark scripts: per scene a row of
images side by side (the first the reference), each shown as a plain sRGB
curve of RGB / the reference's 99th percentile."""
import numpy as np


def comparison_strips(rows, path):
    """Write rows (a list of image tuples, (H, W, >=3) with row 0 at the
    bottom, the reference first) as one PNG at path."""
    from PIL import Image
    strips = []
    for images in rows:
        ref = images[0]
        scale = max(np.quantile(ref[..., :3], 0.99), 1e-6)
        tiles = [np.clip(img[..., :3] / scale, 0, 1) ** (1 / 2.2) for img in images]
        gap = np.ones((ref.shape[0], 2, 3))
        row = [tiles[0]]
        for tile in tiles[1:]:
            row += [gap, tile]
        strips.append(np.concatenate(row, axis=1)[::-1])
        strips.append(np.ones((2, strips[-1].shape[1], 3)))
    Image.fromarray((np.concatenate(strips[:-1]) * 255).astype(np.uint8)).save(path)
