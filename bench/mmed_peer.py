"""The MMED measurement in scikit-image + SciPy, the peer of `mmed` for docs/BENCHMARKS.md.

Same steps and the same answer as `mmed measure` with its defaults: Otsu threshold
(`threshold_otsu`, 256 bins over [min, max]), foreground above it, 4-connected labelling
(`label(connectivity=1)`), components touching the border removed, components smaller than
MIN_AREA pixels removed, centroid + equivalent-area radius per component (`regionprops`),
nearest neighbours with a k-d tree (`scipy.spatial.cKDTree`), mean distance.

    python bench/mmed_peer.py FIELD.npy [--reps 30] [--min-area 64] [--skimage-defaults]

Prints one JSON object: median and minimum wall time per measurement (ms) and the result.

Two details are matched to mmed so both compute the same MMED (checked by bench/mmed.sh):
skimage returns the *centre* of the Otsu bin, mmed splits at the bin's upper *edge* (pixels of
bin k* are background), so the peer thresholds at centre + half a bin; and
`skimage.segmentation.clear_border` re-labels with 8-connectivity, which would also remove
4-connected blobs that touch a border blob at a corner, so the peer drops the labels found on
the border itself. `--skimage-defaults` uses `img > threshold_otsu(img)` and `clear_border`
as they are instead (same cost, a different answer).
"""
import argparse
import json
import time

import numpy as np
import scipy
import skimage
from scipy.spatial import cKDTree
from skimage.filters import threshold_otsu
from skimage.measure import label, regionprops
from skimage.segmentation import clear_border


def mmed(img, min_area, skimage_defaults=False):
    t = threshold_otsu(img, nbins=256)
    if skimage_defaults:
        lab = label(clear_border(img > t), connectivity=1)
    else:
        edge = t + 0.5 * (float(img.max()) - float(img.min())) / 256.0
        lab = label(img >= edge, connectivity=1)
        border = np.unique(np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]]))
        lab[np.isin(lab, border[border > 0])] = 0
        t = edge
    props = regionprops(lab)
    kept = [p for p in props if p.area >= min_area]
    centres = np.array([p.centroid for p in kept])
    radii = np.array([np.sqrt(p.area / np.pi) for p in kept])
    d, _ = cKDTree(centres).query(centres, k=2)
    return t, len(props), len(centres), float(d[:, 1].mean()), float(radii.mean())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("npy")
    ap.add_argument("--reps", type=int, default=30)
    ap.add_argument("--min-area", type=int, default=None,
                    help="pixels; default as mmed: max(1, round(h*w/128^2))")
    ap.add_argument("--skimage-defaults", action="store_true",
                    help="img > threshold_otsu(img) and clear_border as they are")
    a = ap.parse_args()
    img = np.load(a.npy)
    h, w = img.shape
    min_area = a.min_area if a.min_area is not None else max(1, round(h * w / 16384))
    res = mmed(img, min_area, a.skimage_defaults)  # warm-up
    times = []
    for _ in range(a.reps):
        t0 = time.perf_counter()
        mmed(img, min_area, a.skimage_defaults)
        times.append((time.perf_counter() - t0) * 1e3)
    times.sort()
    t, comps, kept, mean_nn, mean_r = res
    print(json.dumps({
        "median_ms": times[len(times) // 2],
        "min_ms": times[0],
        "threshold": float(t),
        "min_area_px": min_area,
        "components_after_border": comps,
        "circles": kept,
        "mmed_px": mean_nn,
        "ral": mean_nn / max(h, w),
        "mean_radius_px": mean_r,
        "versions": f"scikit-image {skimage.__version__}, scipy {scipy.__version__}, numpy {np.__version__}",
    }))


if __name__ == "__main__":
    main()
