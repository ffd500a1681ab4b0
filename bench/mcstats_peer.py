"""Peer of mcstats for bench/mcstats.sh: the same table and mean curves with NumPy/SciPy,
timed, and a check of mcstats' numbers.

usage: mcstats_peer.py RUNS STATS TEN TEN_STATS [--reps N]
  RUNS       folder of run directories (summary.json + curve.csv), searched recursively
  STATS      mcstats output for RUNS (table.csv, curve_*.csv)
  TEN        folder of 10 run directories of one group
  TEN_STATS  mcstats --subsample output for TEN
Prints JSON: timings and the largest relative differences.
"""
import csv, itertools, json, math, os, sys, time

import numpy as np
import scipy
from scipy import stats as st


def find_runs(root):
    out = []
    for d, _, files in os.walk(root):
        if "summary.json" in files:
            out.append(d)
    return sorted(out)


def read(d, curves):
    s = json.load(open(os.path.join(d, "summary.json")))
    tags = {k: v for k, v in s["tags"].items() if k not in ("realization", "seed")}
    spec = s["specimen"]
    kind = next(iter(spec))
    bend = tags.get("test") == "bending" or (kind == "Prism" and (tags.get("geometry") == "beam" or abs(spec[kind]["lx"] - 4 * spec[kind]["ly"]) <= 1e-6 * spec[kind]["lx"]))
    pk = s["peak"]
    fp, dp = (pk["force_N"] / 1000, pk["displacement_mm"]) if bend else (pk["stress_MPa"], pk["strain"])
    c = None
    if curves:
        a = np.loadtxt(os.path.join(d, "curve.csv"), delimiter=",", skiprows=1)
        c = (a[:, 2], a[:, 3] / 1000) if bend else (a[:, 5], a[:, 4])
    return tags, fp, dp, c


def envelope(cs, n=300):
    end = min(d.max() for d, _ in cs)
    x = np.minimum(end * np.arange(n) / (n - 1), end)
    ys = np.array([np.interp(x, np.maximum.accumulate(d), f) for d, f in cs])
    return x, ys.mean(0), ys.min(0), ys.max(0)


def table(dirs, curves):
    groups = {}
    for d in dirs:
        tags, fp, dp, c = read(d, curves)
        groups.setdefault(tuple(sorted(tags.items())), []).append((fp, dp, c))
    res = {}
    for k, v in groups.items():
        fp = np.array([x[0] for x in v]); dp = np.array([x[1] for x in v])
        r = {"fp": (fp.mean(), fp.std(ddof=1)), "dp": (dp.mean(), dp.std(ddof=1))}
        if curves:
            r["curve"] = envelope([x[2] for x in v])
        res[k] = r
    return res


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


def main():
    args = sys.argv[1:]
    reps = 5
    if "--reps" in args:
        i = args.index("--reps"); reps = int(args[i + 1]); del args[i:i + 2]
    runs, stats_dir, ten, ten_stats = args
    dirs = find_runs(runs)

    def timed(f):
        f()
        ts = []
        for _ in range(reps):
            t0 = time.perf_counter(); f(); ts.append(1e3 * (time.perf_counter() - t0))
        return float(np.median(ts))

    t_curves = timed(lambda: table(dirs, True))
    t_table = timed(lambda: table(dirs, False))
    res = table(dirs, True)

    # group statistics against table.csv
    max_stats = 0.0
    rows = list(csv.DictReader(open(os.path.join(stats_dir, "table.csv"))))
    keys = [k for k in rows[0] if k not in ("group",) and not k.startswith(("fp_", "dp_", "test", "n", "reference", "crack_", "kinetic", "post_peak"))]
    for row in rows:
        k = tuple(sorted((key, row[key]) for key in keys if row[key] != ""))
        r = res[k]
        for q in ("fp", "dp"):
            m, s = r[q]
            max_stats = max(max_stats, rel(float(row[f"{q}_mean"]), m), rel(float(row[f"{q}_sd"]), s),
                            rel(float(row[f"{q}_cov_pct"]), 100 * s / abs(m)))
    # mean curves against curve_*.csv (the group's slug is not recomputed: match by first values)
    max_curve = 0.0
    ours = {}
    for f in os.listdir(stats_dir):
        if f.startswith("curve_") and f.endswith(".csv"):
            a = np.loadtxt(os.path.join(stats_dir, f), delimiter=",", skiprows=1)
            ours[f] = a
    for k, r in res.items():
        x, mean, lo, hi = r["curve"]
        best = min(ours.values(), key=lambda a: abs(a[-1, 0] - x[-1]) + abs(a[:, 1].max() - mean.max()))
        max_curve = max(max_curve, float(np.max(np.abs(best[:, 1] - mean)) / np.abs(mean).max()))

    # exhaustive subsampling of 10 runs
    vals = [read(d, False)[1] for d in find_runs(ten)]
    n = len(vals)
    sub = [r for r in csv.DictReader(open(next(os.path.join(ten_stats, f) for f in os.listdir(ten_stats) if f.startswith("subsample_")))) if r["quantity"] == "F@P"]
    max_sub = 0.0
    checked = 0
    for row in sub:
        k = int(row["k"])
        assert row["exhaustive"] == "true" and int(row["subsets"]) == math.comb(n, k)
        m = []; s = []
        for c in itertools.combinations(vals, k):
            c = np.array(c); m.append(c.mean()); s.append(c.std(ddof=1))
        m = np.array(m); s = np.array(s); checked += len(m)
        t = st.t.ppf(0.975, k - 1) / math.sqrt(k)
        lo_f = math.sqrt((k - 1) / st.chi2.ppf(0.975, k - 1)); hi_f = math.sqrt((k - 1) / st.chi2.ppf(0.025, k - 1))
        want = {
            "mean_fractile": np.quantile(m, 0.05), "mean_of_means": m.mean(),
            "t_upper_mean": (m + t * s).mean(), "t_upper_max": (m + t * s).max(),
            "t_lower_mean": (m - t * s).mean(), "t_lower_min": (m - t * s).min(),
            "sd_fractile": np.quantile(s, 0.05), "mean_of_sds": s.mean(),
            "chi2_upper_mean": (hi_f * s).mean(), "chi2_upper_max": (hi_f * s).max(),
            "chi2_lower_mean": (lo_f * s).mean(), "chi2_lower_min": (lo_f * s).min(),
        }
        for key, w in want.items():
            max_sub = max(max_sub, rel(float(row[key]), float(w)))
    print(json.dumps({
        "table_and_curves_ms": t_curves, "table_only_ms": t_table,
        "max_rel_stats": max_stats, "max_rel_curve": max_curve,
        "max_rel_subsample": max_sub, "subsets_checked": checked,
        "versions": f"Python {sys.version.split()[0]}, NumPy {np.__version__}, SciPy {scipy.__version__}",
    }))


if __name__ == "__main__":
    main()
