"""scikit-image's determinant-of-Hessian blob detector, the peer of `mmed --detector surf`.

    python bench/mmed_surf_peer.py MASK.npy CIRCLES.csv [--reps 10] [--min-sigma S]
        [--max-sigma S] [--num-sigma N] [--threshold T]

MASK.npy is the binary image mmed's detector sees (the components kept by the boundary and
area filters, written by `mmed_bench --mask-npy`), CIRCLES.csv mmed's blobs on it
(`mmed_bench --circles-csv`: x, y, r in pixels, x along numpy's second axis). Runs
`skimage.feature.blob_doh` on the same image (as float 0/1) with the sigma range of mmed's
inner scales, times it (median of --reps after a warm-up) and compares the centres: each
mmed blob is matched to the nearest skimage blob. Prints one JSON object.

skimage's blob_doh is also a box-filter approximation of det H on an integral image, but on
a linear sigma grid with its own normalisation and threshold; the comparison is of where the
blobs are, not of their response values.
"""

import argparse
import json
import time

import numpy as np
import skimage
from scipy.spatial import cKDTree
from skimage.feature import blob_doh


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mask")
    ap.add_argument("circles")
    ap.add_argument("--reps", type=int, default=10)
    ap.add_argument("--min-sigma", type=float, default=2.0)
    ap.add_argument("--max-sigma", type=float, default=60.0)
    ap.add_argument("--num-sigma", type=int, default=20)
    ap.add_argument("--threshold", type=float, default=0.01)
    a = ap.parse_args()
    img = np.load(a.mask).astype(np.float64)
    ours = np.loadtxt(a.circles, delimiter=",", skiprows=1, ndmin=2)

    def run():
        return blob_doh(img, min_sigma=a.min_sigma, max_sigma=a.max_sigma,
                        num_sigma=a.num_sigma, threshold=a.threshold)

    blobs = run()  # warm-up
    times = []
    for _ in range(a.reps):
        t0 = time.perf_counter()
        blobs = run()
        times.append((time.perf_counter() - t0) * 1e3)
    # skimage returns (row, col, sigma) at pixel indices; mmed's centres are at i + 1/2
    peer_xy = np.column_stack([blobs[:, 1] + 0.5, blobs[:, 0] + 0.5]) if len(blobs) else np.zeros((0, 2))
    matched, dist = 0, []
    if len(ours) and len(peer_xy):
        tree = cKDTree(peer_xy)
        d, _ = tree.query(ours[:, :2])
        dist = d.tolist()
        matched = int(np.sum(d < 0.5 * ours[:, 2]))
    print(json.dumps({
        "median_ms": float(np.median(times)),
        "min_ms": float(np.min(times)),
        "peer_blobs": int(len(blobs)),
        "mmed_blobs": int(len(ours)),
        "matched_within_half_radius": matched,
        "median_centre_distance_px": float(np.median(dist)) if dist else None,
        "versions": {"skimage": skimage.__version__, "numpy": np.__version__},
    }))


if __name__ == "__main__":
    main()
