#!/usr/bin/env bash
# mmed benchmark: one MMED measurement end to end (Otsu threshold, labelling, boundary and
# area filters, circle fits, nearest neighbours) on 1024² rfgen fields, median of 30 runs,
# beside scikit-image + SciPy (threshold_otsu + clear_border + label + regionprops +
# cKDTree) on the same image in the same run. Target: under 20 ms per 1024² slice.
# Prints a Markdown section on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=$(bash bench/venv.sh)
if ! "$PY" -c 'import skimage, scipy, numpy' 2>/dev/null; then
  "$(dirname "$PY")/pip" install -q numpy scipy scikit-image >&2
fi
REPS=${REPS:-30}
N=${N:-1024}
cargo build --release -q -p mmed --example mmed_bench >&2
EX=target/release/examples/mmed_bench
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
echo "### mmed measure (2D, ${N}², default options: 4-connectivity, area fit, automatic min-area)"
echo
echo "| field | circles | mmed 1 thread (ms) | mmed all threads (ms) | scikit-image (ms) | skimage / mmed (1 thread) | MMED px mmed / skimage |"
echo "|---|---|---|---|---|---|---|"
for a in 1.0 1.5; do
  "$EX" --n "$N" --a "$a" --reps "$REPS" --threads 1 --npy "$tmp/f.npy" > "$tmp/one.json"
  "$EX" --n "$N" --a "$a" --reps "$REPS" --threads 0 > "$tmp/all.json"
  "$PY" bench/mmed_peer.py "$tmp/f.npy" --reps "$REPS" > "$tmp/peer.json"
  python3 - "$a" "$tmp/one.json" "$tmp/all.json" "$tmp/peer.json" <<'PYEOF'
import json, sys
a = sys.argv[1]
one, all_, peer = (json.load(open(p)) for p in sys.argv[2:5])
print(f"| a = {a} (amplitude) | {one['circles']} | {one['median_ms']:.2f} | {all_['median_ms']:.2f} "
      f"| {peer['median_ms']:.2f} | {peer['median_ms'] / one['median_ms']:.1f}× "
      f"| {one['mmed_px']:.2f} / {peer['mmed_px']:.2f} |")
PYEOF
done
echo
echo "Median of $REPS runs after a warm-up; the field is in memory (no file reading) for both."
echo "Stage medians of the last mmed run (1 thread, ms): $(python3 -c "import json; print(json.load(open('$tmp/one.json'))['stages_median_ms'])")."
echo "Peer: $(python3 -c "import json; print(json.load(open('$tmp/peer.json'))['versions'])")."
