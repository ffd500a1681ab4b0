#!/usr/bin/env bash
# mmed benchmark: one MMED measurement end to end (Otsu threshold, labelling, boundary and
# area filters, circle fits, nearest neighbours) on 1024² rfgen fields, median of 30 runs,
# beside scikit-image + SciPy (threshold_otsu + clear_border + label + regionprops +
# cKDTree) on the same image in the same run. Target: under 20 ms per 1024² slice.
# Prints a Markdown section on stdout. Knobs: N (image side, default 1024), REPS (default 30);
# BENCH_SMOKE=1: 128², 2 repetitions (bench/lib.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/lib.sh
PY=$(peer_python numpy,scipy,skimage numpy scipy scikit-image)
if smoke; then N=${N:-128}; REPS=${REPS:-2}; fi
REPS=${REPS:-30}
N=${N:-1024}
BIN=${BIN:-target/release}
build -p mmed --example mmed_bench
build -p mmed -p rfgen --bins
EX=$BIN/examples/mmed_bench
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
echo "### mmed measure (2D, ${N}², default options: 4-connectivity, area fit, automatic min-area)"
echo
echo "| field | circles | mmed 1 thread (ms) | mmed all threads (ms) | scikit-image (ms) | skimage / mmed (1 thread) | MMED px mmed / skimage |"
echo "|---|---|---|---|---|---|---|"
for a in 1.0 1.5; do
  "$EX" --n "$N" --a "$a" --reps "$REPS" --threads 1 --npy "$tmp/f.npy" > "$tmp/one.json"
  "$EX" --n "$N" --a "$a" --reps "$REPS" --threads 0 > "$tmp/all.json"
  if [ -n "$PY" ]; then "$PY" bench/mmed_peer.py "$tmp/f.npy" --reps "$REPS" > "$tmp/peer.json"; else echo null > "$tmp/peer.json"; fi
  python3 - "$a" "$tmp/one.json" "$tmp/all.json" "$tmp/peer.json" <<'PYEOF'
import json, sys
a = sys.argv[1]
one, all_, peer = (json.load(open(p)) for p in sys.argv[2:5])
if peer is None:
    cells = f"– | – | {one['mmed_px']:.2f} / –"
else:
    cells = (f"{peer['median_ms']:.2f} | {peer['median_ms'] / one['median_ms']:.1f}× "
             f"| {one['mmed_px']:.2f} / {peer['mmed_px']:.2f}")
print(f"| a = {a} (amplitude) | {one['circles']} | {one['median_ms']:.2f} | {all_['median_ms']:.2f} | {cells} |")
PYEOF
done
echo
echo "Median of $REPS runs after a warm-up; the field is in memory (no file reading) for both."
echo "Stage medians of the last mmed run (1 thread, ms): $(python3 -c "import json; print(json.load(open('$tmp/one.json'))['stages_median_ms'])")."
if [ -n "$PY" ]; then
  echo "Peer: $(python3 -c "import json; print(json.load(open('$tmp/peer.json'))['versions'])")."
else
  echo "Peer: scikit-image and SciPy are not installed here, no peer figures."
fi

# SURF detector (issue 15): mmed --detector surf against the components detector on the
# same field, and scikit-image's blob_doh on the binary image mmed's detector sees.
echo
echo "### mmed measure --detector surf (2D, ${N}², power a = 3 and 2), against the components detector and scikit-image blob_doh"
echo
echo "| field | components: circles, ms (1 thread) | surf: blobs, ms (1 thread) | surf all threads (ms) | surf / components | end to end, mmed measure FILE (1 thread): components / surf (ms) | end to end: surf / components | blob_doh: blobs, ms | blob_doh / surf | mmed blobs matched by blob_doh (< r/2), median centre distance |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for a in 3.0 2.0; do
  "$EX" --n "$N" --a "$a" --convention power --reps "$REPS" --threads 1 > "$tmp/c1.json"
  "$EX" --n "$N" --a "$a" --convention power --reps "$REPS" --threads 1 --detector surf \
    --mask-npy "$tmp/mask.npy" --circles-csv "$tmp/circles.csv" > "$tmp/s1.json"
  "$EX" --n "$N" --a "$a" --convention power --reps "$REPS" --threads 0 --detector surf > "$tmp/sa.json"
  # the same field as a file, and the command a user runs, as a whole process (start-up, reading
  # the field, the measurement, the report), alternating the two detectors
  "$BIN/rfgen" random --dim 2 --n "$N" --a "$a" --convention power --seed 1 -q -o "$tmp/f.field" > /dev/null
  python3 - "$BIN/mmed" "$tmp/f.field" "$REPS" > "$tmp/e2e.json" <<'PYEOF'
import json, statistics, subprocess, sys, time
mmed, field, reps = sys.argv[1], sys.argv[2], int(sys.argv[3])
ms = {"components": [], "surf": []}
for _ in range(reps + 1):
    for det in ms:
        t = time.perf_counter()
        subprocess.run([mmed, "measure", field, "--detector", det, "--threads", "1", "-q",
                        "-o", field + "." + det + ".json"], stdout=subprocess.DEVNULL, check=True)
        ms[det].append(1e3 * (time.perf_counter() - t))
print(json.dumps({det: statistics.median(v[1:]) for det, v in ms.items()}))
PYEOF
  if [ -n "$PY" ]; then
    "$PY" bench/mmed_surf_peer.py "$tmp/mask.npy" "$tmp/circles.csv" --reps "$(smoke && echo 1 || echo 5)" > "$tmp/doh.json"
  else
    echo null > "$tmp/doh.json"
  fi
  python3 - "$a" "$tmp/c1.json" "$tmp/s1.json" "$tmp/sa.json" "$tmp/doh.json" "$tmp/e2e.json" <<'PYEOF'
import json, sys
a = sys.argv[1]
c1, s1, sa, doh, e2e = (json.load(open(p)) for p in sys.argv[2:7])
if doh is None:
    peer = "– | – | –"
else:
    peer = (f"{doh['peer_blobs']}, {doh['median_ms']:.1f} | {doh['median_ms'] / s1['median_ms']:.1f}× "
            f"| {doh['matched_within_half_radius']} of {doh['mmed_blobs']}, {doh['median_centre_distance_px']:.2f} px")
print(f"| a = {a} (power) | {c1['circles']}, {c1['median_ms']:.2f} | {s1['circles']}, {s1['median_ms']:.2f} "
      f"| {sa['median_ms']:.2f} | {s1['median_ms'] / c1['median_ms']:.1f}× "
      f"| {e2e['components']:.1f} / {e2e['surf']:.1f} | {e2e['surf'] / e2e['components']:.2f}× | {peer} |")
PYEOF
done
echo
if [ -n "$PY" ]; then
  echo "blob_doh: min_sigma 2, max_sigma 60, num_sigma 20, threshold 0.01 (its default), on the same 0/1 image; $(python3 -c "import json; print(json.load(open('$tmp/doh.json'))['versions'])")."
else
  echo "blob_doh: scikit-image is not installed here, no peer figures."
fi
