"""The rfgen synthesis in numpy (float64), the peer of `rfgen random` for docs/BENCHMARKS.md.

Same steps: white noise, rfftn, multiply by |k|^-a (DC removed), irfftn, standardize.
Prints the median wall time of REPS runs (seconds) and the peak RSS (MiB).
"""
import resource
import sys
import time

import numpy as np


def synth(n, a, rng):
    w = rng.standard_normal((n, n, n))
    spec = np.fft.rfftn(w)
    kx = np.fft.rfftfreq(n) * n
    ky = np.fft.fftfreq(n) * n
    k2 = kx[None, None, :] ** 2 + ky[None, :, None] ** 2 + ky[:, None, None] ** 2
    k2[0, 0, 0] = 1.0
    amp = k2 ** (-a / 2.0)
    amp[0, 0, 0] = 0.0
    spec *= amp
    f = np.fft.irfftn(spec, s=(n, n, n), axes=(0, 1, 2))
    return (f - f.mean()) / f.std()


def main():
    n = int(sys.argv[1])
    reps = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    rng = np.random.default_rng(1)
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f = synth(n, 3.0, rng)
        times.append(time.perf_counter() - t0)
        del f
    times.sort()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"{times[len(times) // 2]:.4f} {peak:.1f} numpy-{np.__version__}")


if __name__ == "__main__":
    main()
