#!/usr/bin/env bash
# rfgen benchmark: 3D synthesis at 128³ and 256³ (noise, FFT, filter, inverse FFT,
# standardization), median of 5 runs, peak RSS of the process, beside numpy in the same run.
# Prints a Markdown section on stdout. BENCH_SMOKE=1: 16³ and 32³, one run (bench/lib.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/lib.sh
BIN=${BIN:-target/release}
if smoke; then SIZES="16 32"; REPS=1; else SIZES="128 256"; REPS=5; fi
PY=$(peer_python numpy numpy)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
echo "### rfgen random (3D, a = 3, amplitude convention)"
echo
echo "| n³ | rfgen median (s) | rfgen peak RSS (MiB) | RSS / output array | numpy f64 median (s) | numpy peak RSS (MiB) | numpy / rfgen |"
echo "|---|---|---|---|---|---|---|"
np_ver=""
for n in $SIZES; do
  med=$(for r in $(seq "$REPS"); do
    "$BIN/rfgen" random --n "$n" --a 3 --seed "$r" -q --json -o "$tmp/f.field" \
      | python3 -c 'import json,sys; d=json.load(sys.stdin); print(sum(d["files"][0]["timings_s"].values()))'
  done | median)
  rss=$(peak_rss_kib "$BIN/rfgen" random --n "$n" --a 3 -q -o "$tmp/f.field")
  np_t=- np_rss=-
  if [ -n "$PY" ]; then
    read -r np_t np_rss np_ver < <(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE "$PY" bench/rfgen_numpy.py "$n" 3)
  fi
  python3 - "$n" "$med" "$rss" "$np_t" "$np_rss" <<'PYEOF'
import sys
n, med = int(sys.argv[1]), float(sys.argv[2])
out = n**3 * 4 / 2**20
rss = "– | –" if sys.argv[3] == "-" else f"{float(sys.argv[3]) / 1024:.0f} | {float(sys.argv[3]) / 1024 / out:.2f}"
if sys.argv[4] == "-":
    peer = "– | – | –"
else:
    npt, nprss = float(sys.argv[4]), float(sys.argv[5])
    peer = f"{npt:.3f} | {nprss:.0f} | {npt / med:.1f}×"
print(f"| {n} | {med:.3f} | {rss} | {peer} |")
PYEOF
done
echo
echo "rfgen times are the sum of its stage timings (file writing excluded); peak RSS is that of the whole"
if [ -n "$PY" ]; then
  echo "\`rfgen random\` process (writing included). numpy: \`numpy.fft.rfftn\`/\`irfftn\` in float64 ($np_ver), same steps."
else
  echo "\`rfgen random\` process (writing included). numpy: not installed here, no peer figures."
fi
