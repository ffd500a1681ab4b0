#!/usr/bin/env bash
# rfgen benchmark: 3D synthesis at 128³ and 256³ (noise, FFT, filter, inverse FFT,
# standardization), median of 5 runs, peak RSS of the process, beside numpy in the same run.
# Prints a Markdown section on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release}
PY=$(bash bench/venv.sh)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
echo "### rfgen random (3D, a = 3, amplitude convention)"
echo
echo "| n³ | rfgen median (s) | rfgen peak RSS (MiB) | RSS / output array | numpy f64 median (s) | numpy peak RSS (MiB) | numpy / rfgen |"
echo "|---|---|---|---|---|---|---|"
for n in 128 256; do
  ts=()
  for r in 1 2 3 4 5; do
    t=$("$BIN/rfgen" random --n "$n" --a 3 --seed "$r" -q --json -o "$tmp/f.field" \
        | python3 -c 'import json,sys; d=json.load(sys.stdin); print(sum(d["files"][0]["timings_s"].values()))')
    ts+=("$t")
  done
  med=$(printf '%s\n' "${ts[@]}" | sort -g | sed -n 3p)
  rss=$( { /usr/bin/time -f '%M' "$BIN/rfgen" random --n "$n" --a 3 -q -o "$tmp/f.field" >/dev/null; } 2>&1 | tail -1)
  out_mib=$(python3 -c "print($n**3*4/2**20)")
  read -r np_t np_rss np_ver < <(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE "$PY" bench/rfgen_numpy.py "$n" 3)
  python3 - "$n" "$med" "$rss" "$out_mib" "$np_t" "$np_rss" <<'PYEOF'
import sys
n, med, rss, out, npt, nprss = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]) / 1024, float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
print(f"| {n} | {med:.3f} | {rss:.0f} | {rss/out:.2f} | {npt:.3f} | {nprss:.0f} | {npt/med:.1f}× |")
PYEOF
done
echo
echo "rfgen times are the sum of its stage timings (file writing excluded); peak RSS is that of the whole"
echo "\`rfgen random\` process (writing included). numpy: \`numpy.fft.rfftn\`/\`irfftn\` in float64 ($np_ver), same steps."
