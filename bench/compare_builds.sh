#!/usr/bin/env bash
# Speed of two builds of the six tools on the same inputs, in one run: for a refactor that
# must not lose speed. Usage: bench/compare_builds.sh OLD_BIN_DIR NEW_BIN_DIR [REPS]
# (directories holding rfgen, mmed, place, tessellate, ldpm-run, mcstats). Each case runs
# REPS times (default 3), old and new alternating, whole processes timed by wall clock;
# prints a Markdown table of the medians and new/old. Inputs are made once with the new
# build: a 3D field (128³), a 2D field (1024², power a = 3), the seed cube (150 mm, d0 = 4,
# IRPP seed 1), its tessellation, 300 steps of the seed cube compression, the demo's runs
# (target/golden-demo, else out/demo).
# Nothing else should run meanwhile (stop background work with SIGSTOP).
set -euo pipefail
cd "$(dirname "$0")/.."
OLD=${1:?old bin dir}
NEW=${2:?new bin dir}
REPS=${3:-3}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
M=pipelines/configs
"$NEW/rfgen" random --n 128 -q -o "$tmp/f3.field"
"$NEW/rfgen" random --dim 2 --n 1024 --a 3 --convention power -q -o "$tmp/f2.field"
"$NEW/place" --config $M/specimens/cube150.toml --config $M/mix/seed.toml --seed 1 -q -o "$tmp/c.particles"
"$NEW/tessellate" "$tmp/c.particles" -o "$tmp/c.tess" -q > /dev/null
# the demo's runs as the golden test last wrote them (make test), else make demo's
RUNS=$(find target/golden-demo -name summary.json -printf '%h\n' 2>/dev/null | sort | tr '\n' ' ')
[ -n "$RUNS" ] || RUNS=$(find out/demo -name summary.json -printf '%h\n' 2>/dev/null | sort | tr '\n' ' ')

cases=(
  "rfgen random 128³|rfgen random --n 128 -q --threads 1 -o $tmp/o.field"
  "mmed measure 1024²|mmed $tmp/f2.field -q --threads 1"
  "mmed --detector surf 1024²|mmed $tmp/f2.field --detector surf -q --threads 1"
  "place seed cube d0 = 4|place --config $M/specimens/cube150.toml --config $M/mix/seed.toml --seed 1 -q --threads 1 -o $tmp/o.particles"
  "tessellate seed cube|tessellate $tmp/c.particles -o $tmp/o.tess -q --threads 1"
  "ldpm-run seed cube, 300 steps|ldpm-run $tmp/c.tess --material $M/materials/seed.toml --config $M/runs/cube_compression.toml -o $tmp/run --set time.max_steps=300 --set output.no_vtk=true --set end.kinetic_error=0 --set end.kinetic_warning=1 -q --threads 1"
)
if [ -n "$RUNS" ]; then
  cases+=("mcstats, demo runs|mcstats $RUNS -o $tmp/stats --no-curves --formats svg -q --threads 1")
fi

now() { date +%s.%N; }
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }

echo "| case | old median (s) | new median (s) | new / old |"
echo "|---|---|---|---|"
for c in "${cases[@]}"; do
  name=${c%%|*}
  cmd=${c#*|}
  : > "$tmp/old.t"; : > "$tmp/new.t"
  for _ in $(seq "$REPS"); do
    for side in old new; do
      dir=$OLD; [ "$side" = new ] && dir=$NEW
      t0=$(now)
      # shellcheck disable=SC2086
      "$dir/"$cmd > /dev/null
      echo "$(now) - $t0" | bc -l >> "$tmp/$side.t"
    done
  done
  o=$(median < "$tmp/old.t"); n=$(median < "$tmp/new.t")
  printf '| %s | %.3f | %.3f | %.3f |\n' "$name" "$o" "$n" "$(echo "$n / $o" | bc -l)"
done
