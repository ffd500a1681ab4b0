#!/usr/bin/env bash
# place benchmark: the seed cube (150 mm, seed mix, d0 = 8, 4, 2 mm, da = 18 mm) with IRPP
# (voxel and uniform samplers) and PGGF on an rfgen random field (64³, a = 3); median of 3 runs
# of the stage timings the tool reports (--json), peak RSS of one run; then the seed cylinder and
# beam at d0 = 4. Prints a Markdown section on stdout.
#
#   bash bench/place.sh            full run (the d0 = 2 rows take tens of seconds)
#   QUICK=1 bash bench/place.sh    d0 = 8 only, 1 run (also with BENCH_SMOKE=1, bench/lib.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/lib.sh
if smoke; then QUICK=1; fi
BIN=${BIN:-target/release}
build -p place -p rfgen
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
MIX=pipelines/configs/mix/seed.toml
CUBE=pipelines/configs/specimens/cube150.toml
if [ "${QUICK:-0}" = 1 ]; then D0S="8"; REPS=1; else D0S="8 4 2"; REPS=3; fi
"$BIN/rfgen" random --n 64 --a 3 --seed 1 -q -o "$tmp/r.field" >/dev/null

# one row: label d0 specimen-config extra-args...
row() {
  local label=$1 d0=$2 spec=$3; shift 3
  local files=()
  for r in $(seq "$REPS"); do
    "$BIN/place" -q --json --config "$MIX" --config "$spec" --d0 "$d0" --seed 1 "$@" \
      -o "$tmp/p.particles" > "$tmp/r$r.json"
    files+=("$tmp/r$r.json")
  done
  local rss
  rss=$(peak_rss_kib "$BIN/place" -q --config "$MIX" --config "$spec" --d0 "$d0" --seed 1 "$@" -o "$tmp/p.particles")
  python3 - "$label" "$d0" "$rss" "${files[@]}" <<'PYEOF'
import json, statistics, sys
label, d0, rss, files = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
rss = "–" if rss == "-" else f"{float(rss) / 1024:.0f}"
rs = [json.load(open(f)) for f in files]
med = lambda key: statistics.median(r["timings"][key] for r in rs)
r = rs[0]
n = r["counts"]["interior"]
place, total = med("placement"), med("total")
print(f"| {label} | {d0} | {n} | {r['counts']['surface']} | {r['attempts']['total']} | "
      f"{med('surface'):.3f} | {place:.3f} | {med('verify'):.3f} | {total:.3f} | {1e6 * total / n:.1f} | {rss} |")
PYEOF
}

echo "### place (seed mix, da = 18 mm, δ_s = 0.1; median of $REPS runs)"
echo
echo "| specimen / scheme | d0 (mm) | particles | surface nodes | attempts | surface (s) | placement (s) | verify (s) | total (s) | µs per particle | peak RSS (MiB) |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for d0 in $D0S; do
  row "cube 150, IRPP (voxel)" "$d0" "$CUBE" --scheme irpp --sampler voxel
  row "cube 150, IRPP (uniform)" "$d0" "$CUBE" --scheme irpp --sampler uniform
  row "cube 150, PGGF-R (rfgen a = 3)" "$d0" "$CUBE" --scheme pggf --field "$tmp/r.field"
done
if [ "${QUICK:-0}" != 1 ]; then
  row "cylinder 150 × 300, IRPP" 4 pipelines/configs/specimens/cylinder150x300.toml
  row "beam 100 × 100 × 400, IRPP" 4 pipelines/configs/specimens/beam100x100x400.toml
  # scaling in N at a fixed packing density: the same mix and d0, larger cubes (1×, 2.8×, 8× the volume)
  for e in 212 300; do
    row "cube $e, IRPP (voxel)" 4 "$CUBE" --edge "$e"
  done
fi
echo
echo "Times are the tool's own stage timings (\`--json\`, file writing excluded); total includes size"
echo "sampling, surface nodes, placement and the gap verification. Targets (issue 4): seed cube d0 = 4"
echo "under 0.5 s, d0 = 2 under 5 s, PGGF at most 2× IRPP, cost about linear in N. PGGF draws fresh"
echo "candidates uniformly in the specimen as the seed prescribes, so it cannot use the IRPP voxel sampler;"
echo "compare it with the uniform-sampler IRPP row for the cost of the priority queue and the field."
echo "Across d0 the simulated fraction grows (0.23, 0.37, 0.46 of the volume for d0 = 8, 4, 2), so the"
echo "placement gets closer to saturation; the cube 212 and 300 rows keep the density and scale N alone."
