#!/usr/bin/env bash
# mcstats benchmark: the statistics of the seed's campaign (600 run directories in the layout
# and with the tags of pipelines/paper.mk, synthetic values, curve.csv of ROWS rows) — reading,
# grouping, the table, 300-point mean curves and ~150 charts (PNG + SVG) — median of REPS runs
# with 1 thread and all threads; the subsampling study of 40 runs (37 sizes × 700 subsets);
# beside a NumPy/SciPy peer that reads the same files and computes the same table and mean
# curves, and that checks mcstats' numbers (group statistics, and an exhaustive subsampling
# of 10 runs against itertools.combinations + scipy.stats quantiles).
# Prints a Markdown section on stdout. Knobs: REPS (default 5), ROWS (default 500);
# BENCH_SMOKE=1: one repetition, 20 rows (bench/lib.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/lib.sh
PY=$(peer_python numpy,scipy numpy scipy)
if smoke; then REPS=${REPS:-1}; ROWS=${ROWS:-20}; fi
REPS=${REPS:-5}
ROWS=${ROWS:-500}
BIN=${BIN:-target/release}
build -p mcstats --bins --example synthetic_campaign
MC=$BIN/mcstats
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$BIN/examples/synthetic_campaign" "$tmp/c" --rows "$ROWS" >&2
mkdir -p "$tmp/ten"
for r in $(seq -f %03g 1 10); do cp -r "$tmp/c/study/r$r" "$tmp/ten/"; done

time_ms() { # command... → median wall time in ms over REPS runs (after one warm-up)
  "$@" >/dev/null
  for _ in $(seq "$REPS"); do
    s=$(date +%s%N); "$@" >/dev/null; e=$(date +%s%N)
    echo $(( (e - s) / 1000000 ))
  done | median
}
one=$(time_ms "$MC" "$tmp/c/runs" -o "$tmp/s1" -q --threads 1)
all=$(time_ms "$MC" "$tmp/c/runs" -o "$tmp/s2" -q --threads 0)
nocurves=$(time_ms "$MC" "$tmp/c/runs" -o "$tmp/s3" -q --threads 1 --no-curves --formats svg)
study=$(time_ms "$MC" "$tmp/c/study" -o "$tmp/s4" -q --threads 1 --subsample)
"$MC" "$tmp/ten" -o "$tmp/s5" -q --subsample >/dev/null
charts=$(ls "$tmp/s1" | grep -c -E '\.(png|svg)$')
if [ -n "$PY" ]; then
  "$PY" bench/mcstats_peer.py "$tmp/c/runs" "$tmp/s1" "$tmp/ten" "$tmp/s5" --reps "$REPS" > "$tmp/peer.json"
else
  echo null > "$tmp/peer.json"
fi

echo "### mcstats (600 synthetic run directories, curve.csv of $ROWS rows)"
echo
echo "| task | mcstats 1 thread (ms) | mcstats all threads (ms) | NumPy/SciPy peer (ms) |"
echo "|---|---|---|---|"
python3 - "$tmp/peer.json" "$one" "$all" "$nocurves" "$study" "$charts" <<'PYEOF'
import json, sys
p = json.load(open(sys.argv[1]))
one, all_, noc, study, charts = sys.argv[2:7]
peer = (lambda key: "–") if p is None else (lambda key: f"{p[key]:.0f} (no charts)")
print(f"| 600 runs: read, group, table, mean curves, {charts} charts | {one} | {all_} | {peer('table_and_curves_ms')} |")
print(f"| 600 runs, --no-curves, SVG only | {noc} | – | {peer('table_only_ms')} |")
print(f"| sample-size study: 40 runs, 37 sizes × 700 subsets, 8 charts | {study} | – | – |")
print()
if p is None:
    print("Peer: NumPy and SciPy are not installed here; no peer figures and no cross-check of the numbers.")
else:
    print(f"Checks against the peer: group means, sds and COVs agree to {p['max_rel_stats']:.1e} (relative); "
          f"mean curves to {p['max_rel_curve']:.1e}; the exhaustive subsampling of 10 runs "
          f"({p['subsets_checked']} subsets over k = 2 … 8) to {p['max_rel_subsample']:.1e}.")
    print(f"Peer: {p['versions']}.")
PYEOF
echo
echo "Median of $REPS runs after a warm-up; files on a local disk (page cache warm)."
