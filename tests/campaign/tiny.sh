#!/usr/bin/env bash
# A tiny campaign through the real binaries (rfgen → place → tessellate → ldpm-run →
# mcstats) with pipelines/paper.mk: beam and cube, IRPP, PGGF-R with a = 2.0 and 3.0, PGGF-G
# with every direction, 2 realizations each (22 runs), and a 5-run sample-size study of the
# cylinder (27 runs in all, about 20 s on 2 cores). Specimens at SCALE=0.15 with d0 = 5 mm and
# loading 20× faster than the seed's, so each run takes a second or two: this checks the
# machinery, not the physics.
#
#   tests/campaign/tiny.sh OUT [BIN] [MAKE_VARIABLES...]
#
# Then checks that the table and every kind of chart exist.
set -euo pipefail
out=${1:?usage: tiny.sh OUT [BIN] [MAKE_VARIABLES...]}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=${2:-$root/target/release}
shift $(( $# >= 2 ? 2 : 1 ))
make --no-print-directory -s -f "$root/pipelines/paper.mk" -j "${JOBS:-2}" \
  BIN="$bin" OUT="$out" GEOMETRIES="beam cube" REPS=2 A_VALUES="2.0 3.0" SS_REPS=5 \
  SCALE=0.15 D0=5 DA=6 SPEED=20 FIELD_N=32 VTK=no CURVE_EVERY=20 "$@"
missing=0
need() {
  local f
  for f in "$@"; do
    if [ ! -s "$out/$f" ]; then echo "tiny.sh: missing $out/$f" >&2; missing=1; fi
  done
}
need stats/table.csv stats/table.md stats/runs.csv stats/stats.json
for g in beam_irpp beam_pggf-r_a2.0 beam_pggf-r_a3.0 beam_pggf-g_Y+ beam_pggf-g_Z+ beam_pggf-g_Z- \
         cube_irpp cube_pggf-r_a2.0 cube_pggf-r_a3.0 cube_pggf-g_Ax cube_pggf-g_Tr; do
  need "stats/fig5_$g.png" "stats/fig5_$g.svg" "stats/curve_$g.csv"
done
for f in beam_pggf-r_a beam_pggf-g_direction cube_pggf-r_a cube_pggf-g_direction; do
  for c in fp_mean fp_cov dp_mean dp_cov normalized; do need "stats/fig6_${f}_$c.png" "stats/fig6_${f}_$c.svg"; done
done
for f in beam_pggf-r_a beam_pggf-g_direction; do
  for c in crack_realizations crack_mean; do need "stats/fig9_${f}_$c.png" "stats/fig9_${f}_$c.svg"; done
done
s=cylinder_pggf-g_Tr_sample-size
need stats/sample-size/table.md stats/sample-size/stats.json "stats/sample-size/subsample_$s.csv"
for c in fp_mean fp_sd dp_mean dp_sd; do need "stats/sample-size/fig8_${s}_$c.png" "stats/sample-size/fig8_${s}_$c.svg"; done
[ "$missing" = 0 ] || exit 1
echo "tiny.sh: campaign complete in $out"
