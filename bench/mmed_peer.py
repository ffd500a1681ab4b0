"""The MMED measurement in scikit-image + SciPy, the peer of `mmed` for docs/BENCHMARKS.md.

Same steps as `mmed measure` with its defaults: Otsu threshold (256 bins), foreground above
it, components touching the border removed, 4-connected labelling, components smaller than
MIN_AREA pixels removed, centroid + equivalent-area radius per component (regionprops),
nearest neighbours with a k-d tree (scipy.spatial.cKDTree), mean distance.

    python bench/mmed_peer.py FIELD.npy [--reps 30] [--min-area 64]

Prints one JSON object: median and minimum wall time per measurement (ms) and the result.
Known differences from mmed (they move MMED by a fraction of a percent, not the timing):
skimage's threshold is the centre of the Otsu bin while mmed splits at the bin edge, and
`clear_border` groups border objects with 8-connectivity.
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


def mmed(img, min_area):
    t = threshold_otsu(img, nbins=256)
    mask = clear_border(img > t)
    lab = label(mask, connectivity=1)
    props = regionprops(lab)
    centres = np.array([p.centroid for p in props if p.area >= min_area])
    radii = np.array([np.sqrt(p.area / np.pi) for p in props if p.area >= min_area])
    d, _ = cKDTree(centres).query(centres, k=2)
    return t, len(props), len(centres), float(d[:, 1].mean()), float(radii.mean())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("npy")
    ap.add_argument("--reps", type=int, default=30)
    ap.add_argument("--min-area", type=int, default=None,
                    help="pixels; default as mmed: max(1, round(h*w/128^2))")
    a = ap.parse_args()
    img = np.load(a.npy)
    h, w = img.shape
    min_area = a.min_area if a.min_area is not None else max(1, round(h * w / 16384))
    res = mmed(img, min_area)  # warm-up
    times = []
    for _ in range(a.reps):
        t0 = time.perf_counter()
        mmed(img, min_area)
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
