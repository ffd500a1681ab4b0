#!/usr/bin/env bash
# Speed of two builds of the six tools on the same inputs, in one run: for a refactor that
# must not lose speed. Usage: bench/compare_builds.sh OLD_BIN_DIR NEW_BIN_DIR [REPS]
# (directories holding rfgen, mmed, place, tessellate, ldpm-run, mcstats). Each case runs
# REPS times (default 3), old and new alternating, whole processes timed by wall clock;
# prints a Markdown table of the medians and new/old. Inputs are made once with the new
# build: a 3D field (128³), a 2D field (1024², power a = 3), the seed cube (150 mm, d0 = 4,
# IRPP seed 1), its tessellation, 300 steps of the seed cube compression, the demo's runs
# (the campaign of target/golden-demo, else of out/demo).
# Nothing else should run meanwhile (stop background work with SIGSTOP).
# BENCH_SMOKE=1: 32³ and 128² fields, the cube at d0 = 8, 120 steps (bench/lib.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/lib.sh
OLD=${1:?old bin dir}
NEW=${2:?new bin dir}
REPS=${3:-3}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
M=pipelines/configs
N3=128 N2=1024 STEPS=300 D0=() RUN_EXTRA=""
# the extensometer's 6 mm search radius holds surface nodes at d0 = 4, not at 8
if smoke; then N3=32 N2=128 STEPS=120 D0=(--d0 8) RUN_EXTRA="--set gauge.0.radius=15"; fi
"$NEW/rfgen" random --n "$N3" -q -o "$tmp/f3.field" >&2
"$NEW/rfgen" random --dim 2 --n "$N2" --a 3 --convention power -q -o "$tmp/f2.field" >&2
"$NEW/place" --config $M/specimens/cube150.toml --config $M/mix/seed.toml "${D0[@]}" --seed 1 -q -o "$tmp/c.particles" >&2
"$NEW/tessellate" "$tmp/c.particles" -o "$tmp/c.tess" -q > /dev/null
# the demo campaign's runs as the golden test last wrote them (make test), else make demo's;
# neither exists on a fresh checkout
RUNS=""
for d in target/golden-demo/runs out/demo/runs; do
  if [ -d "$d" ]; then RUNS=$d; break; fi
done

cases=(
  "rfgen random ${N3}³|rfgen random --n $N3 -q --threads 1 -o $tmp/o.field"
  "mmed measure ${N2}²|mmed $tmp/f2.field -q --threads 1"
  "mmed --detector surf ${N2}²|mmed $tmp/f2.field --detector surf -q --threads 1"
  "place seed cube d0 = ${D0[1]:-4}|place --config $M/specimens/cube150.toml --config $M/mix/seed.toml ${D0[*]} --seed 1 -q --threads 1 -o $tmp/o.particles"
  "tessellate seed cube|tessellate $tmp/c.particles -o $tmp/o.tess -q --threads 1"
  "ldpm-run seed cube, $STEPS steps|ldpm-run $tmp/c.tess --material $M/materials/seed.toml --config $M/runs/cube_compression.toml -o $tmp/run --set time.max_steps=$STEPS --set output.no_vtk=true --set end.kinetic_error=0 --set end.kinetic_warning=1 $RUN_EXTRA -q --threads 1"
)
if [ -n "$RUNS" ]; then
  cases+=("mcstats, demo runs|mcstats $RUNS -o $tmp/stats --no-curves --formats svg -q --threads 1")
fi

now() { date +%s.%N; }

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
      awk -v a="$(now)" -v b="$t0" 'BEGIN {print a - b}' >> "$tmp/$side.t"
    done
  done
  o=$(median < "$tmp/old.t"); n=$(median < "$tmp/new.t")
  printf '| %s | %.3f | %.3f | %.3f |\n' "$name" "$o" "$n" "$(awk -v n="$n" -v o="$o" 'BEGIN {print n / o}')"
done
