#!/usr/bin/env bash
# ldpm-run benchmark: facet throughput (elastic and full law) on the tessellated seed cube
# (150 mm, d0 = 4, IRPP), per-step time and peak memory, beside Yade's CPM model (cost per
# interaction per step) in the same run. Prints a Markdown section on stdout.
# Knobs: STEPS (default 300), REPS (throughput rows: best of REPS runs, default 3), D0 (the
# cube's d0, default the mix's 4 mm), PEAK, PEAK_ALL,
# PEAK_UNSCALED, PEAK_T_END (below). BENCH_SMOKE=1: d0 = 8 mm, 120 steps, the peak rows
# (all three specimens) cut at 120 steps, nothing installed (bench/lib.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/lib.sh
BIN=${BIN:-target/release}
if smoke; then STEPS=${STEPS:-120}; D0=${D0:-8}; PEAK_ALL=${PEAK_ALL:-1}; fi
STEPS=${STEPS:-300}
if smoke; then REPS=${REPS:-1}; fi
REPS=${REPS:-3}
D0_ARGS=()
if [ -n "${D0:-}" ]; then D0_ARGS=(--d0 "$D0"); fi
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
build -p ldpm-run -p place -p tessellate --bins
build -p ldpm-run --example bandwidth
"$BIN/place" -c pipelines/configs/specimens/cube150.toml -c pipelines/configs/mix/seed.toml "${D0_ARGS[@]}" --seed 1 -q -o "$tmp/cube.particles" > /dev/null
"$BIN/tessellate" "$tmp/cube.particles" -o "$tmp/cube.tess" -q > /dev/null
sed 's/^vtk_every = 0/vtk_every = 0\nno_vtk = true/' pipelines/configs/runs/cube_compression.toml > "$tmp/run.toml"
# the extensometer's 6 mm search radius holds surface nodes at d0 = 4; coarser smoke cubes need more
if smoke; then sed -i 's/^radius = 6.0/radius = 15.0/' "$tmp/run.toml"; fi
sed 's/^law = "cusatis"/law = "elastic"/' pipelines/configs/materials/seed.toml > "$tmp/elastic.toml"
once() { # law threads law-file kernel rep: one run of a throughput row
  local out="$tmp/r_$1_$2_$4"
  local timer=()
  if [ -x /usr/bin/time ]; then timer=(/usr/bin/time -o "$out.$5.rss" -f '%M'); fi
  # A few hundred steps into the ramp the kinetic energy is still a large share of the
  # external work: the quasi-static end check means nothing for a throughput probe.
  if ! "${timer[@]}" "$BIN/ldpm-run" "$tmp/cube.tess" --material "$3" \
       --config "$tmp/run.toml" -o "$out" --threads "$2" --kernel "$4" -q --json \
       --set end.kinetic_error=0 --set end.kinetic_warning=1 > "$out.$5.json" 2> "$out.err"; then
    echo "bench/ldpm-run.sh: ldpm-run ($1, $2 threads, $4 kernel) failed:" >&2
    cat "$out.err" >&2
    exit 1
  fi
}
row() { # law threads kernel: the fastest of its REPS runs is the row (and $out.json)
  python3 - "$1" "$2" "$tmp/r_$1_$2_$3" "$REPS" <<'PY'
import json, os, shutil, sys
law, threads, out, reps = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
runs = [(json.load(open(f"{out}.{r}.json")), r) for r in range(1, reps + 1)]
d, best = min(runs, key=lambda x: x[0]["timings"]["per_step_s"])
shutil.copy(f"{out}.{best}.json", f"{out}.json")
f = d["model"]["facets"]
t = d["timings"]
rss = f"{out}.{best}.rss"
if os.path.exists(rss):
    kb = float(open(rss).read().split()[-1])
    mem = f"{kb/1024:.0f} | {kb*1024/f:.0f}"
else:
    mem = "– | –"
print(f"| {law} | {t['kernel']} | {threads} | {f} | {d['steps']} | {t['per_step_s']*1e3:.1f} | {t['ns_per_facet_step']:.1f} | {mem} |")
PY
}
DT=$("$BIN/ldpm-run" "$tmp/cube.tess" --material "$tmp/elastic.toml" --config "$tmp/run.toml" -o "$tmp/probe" --set time.max_steps=1 -q --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["time_step"]["dt_s"])')
TEND=$(python3 -c "print($DT * $STEPS)")
sed -i "s/^t_end = .*/t_end = $TEND/" "$tmp/run.toml"
echo "### ldpm-run facet throughput (seed cube 150 mm, d0 = ${D0:-4}, IRPP; $STEPS steps)"
echo
echo "| law | kernel | threads | facets | steps | ms/step | ns/facet/step | peak RSS (MiB) | bytes/facet |"
echo "|---|---|---|---|---|---|---|---|---|"
KERNELS=(scalar avx2 avx512)
# the elastic law has no lanes: every kernel runs it as the scalar one (docs/ldpm-run.md,
# Kernels), so it gets the scalar rows only
kernels_of() { if [ "$1" = elastic ]; then echo scalar; else echo "${KERNELS[@]}"; fi; }
law_file() { if [ "$1" = elastic ]; then echo "$tmp/elastic.toml"; else echo pipelines/configs/materials/seed.toml; fi; }
# Each rep runs every row once, so that a drift of the VM's speed between minutes hits
# every row alike (rows run back to back REPS times once made the kinematics pass of the
# bound table, measured minutes later, slower than the elastic law's whole step).
for rep in $(seq "$REPS"); do
  for law in elastic cusatis; do
    for threads in 1 2; do
      for kernel in $(kernels_of $law); do once $law $threads "$(law_file $law)" $kernel "$rep"; done
    done
  done
done
for law in elastic cusatis; do
  for threads in 1 2; do
    for kernel in $(kernels_of $law); do row $law $threads $kernel; done
  done
done
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
def ns(law, threads, kernel):
    return json.load(open(f"{tmp}/r_{law}_{threads}_{kernel}.json"))["timings"]["ns_per_facet_step"]
def ran(threads, kernel):
    return json.load(open(f"{tmp}/r_cusatis_{threads}_{kernel}.json"))["timings"]["kernel"]
def vs(slow, fast):
    return ", ".join(f"{threads} thread{'s' if threads > 1 else ''} {ns('cusatis', threads, slow) / ns('cusatis', threads, fast):.2f}×" for threads in (1, 2))
for kernel in ("avx2", "avx512"):
    print()
    print(f"Full law, kernel {kernel} ({ran(1, kernel)} here) against scalar (scalar time / its time, same run): {vs('scalar', kernel)}.")
print()
print(f"Full law, avx512 against avx2 (avx2 time / avx512 time): {vs('avx2', 'avx512')}.")
PY
echo
echo "Wall time of the step loop only (setup, the stable-step estimate and file I/O excluded), best of $REPS runs each, the rows' runs taken in turn (each rep runs every row once); peak RSS of the whole process (that of the fastest run), no VTK snapshots. The default kernel, vector, is the avx2 rows' (four lanes, also where the CPU has AVX-512: docs/ldpm-run.md, Kernels); the elastic law has no lanes, every kernel runs it as the scalar one, so it has scalar rows only. Every kernel gives the same numbers bit for bit (tools/ldpm-run/tests/kernels.rs); kernel/ISA as summary.json records it (a kernel the CPU lacks runs the widest it has)."
echo
# The memory-bandwidth limit beside it (issue 19): a STREAM-like triad, and the step under
# the kinematics alone, the elastic law and the Cusatis law on one model in one process,
# their passes alternating (tools/ldpm-run/examples/bandwidth.rs), 1 and 2 threads; each as
# a multiple of the time its bytes per facet would take at the triad's bandwidth.
for threads in 1 2; do
  "$BIN/examples/bandwidth" "$tmp/cube.tess" --steps "$STEPS" --threads $threads \
    --config "$tmp/run.toml" --material pipelines/configs/materials/seed.toml > "$tmp/bw_$threads.json"
done
echo "### ldpm-run against the memory-bandwidth bound (the same cube and steps)"
echo
echo "| law | kernel | threads | triad (GB/s) | bytes/facet/step (model) | bound (ns/facet/step) | measured (ns/facet/step) | measured / bound |"
echo "|---|---|---|---|---|---|---|---|"
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
for threads in (1, 2):
    bw = json.load(open(f"{tmp}/bw_{threads}.json"))
    for law in ("kinematics", "elastic", "cusatis"):
        l = bw["laws"][law]
        ns = l["ns_per_facet_step"]
        print(f"| {law} | {l['kernel']} | {threads} | {bw['triad_gb_s']:.1f} | {l['bytes_per_facet_step']:.0f} | {l['bound_ns']:.2f} | {ns:.1f} | {ns / l['bound_ns']:.1f}× |")
PY
echo
echo "Triad: best of 10 over three 64 MiB arrays (24 bytes per element, as STREAM counts them). Measured: the solver's step (strains, stresses, forces, assembly, integration; the default kernel: the full law on AVX2's lanes, the kinematics and the elastic law, which have none, on the scalar kernel) on one model in one process, best of 3 passes of $STEPS steps per law, the laws' passes alternating; kinematics: no constitutive update (the stresses stay as they are). These are not the throughput table's runs (whole processes at other moments): compare within this table. Bytes per facet: each array a step reads or writes counted once (facet records, strains, stresses, history; per-tet volumes and force records; per-node state, masses, forces, tet lists), a lower bound. A multiple near 1 is bound by memory; a large one by the arithmetic."
echo
# Wall time to the peak at the seed rates, full law, 2 threads, with the recommended
# quick-look setting (power step, uniform mass scaling 16, docs/ACCURACY.md):
# PEAK=1 (default) the seed cube (8 mm/s, about 15 min); PEAK_ALL=1 also the seed beam
# (2 mm/s, about 12 min) and the seed cylinder (5 mm/s, about 45 min); PEAK_UNSCALED=1 the
# cube also without mass scaling (about an hour). PEAK_T_END overrides t_end (script tests).
peak_row() { # label tess run-config extra-set-args...
  local label=$1 tess=$2 config=$3; shift 3
  local out="$tmp/peak_${label//[^A-Za-z0-9]/_}"
  local tend=()
  if [ -n "${PEAK_T_END:-}" ]; then tend=(--t-end "$PEAK_T_END"); fi
  if smoke; then
    tend=(--set time.max_steps=120 --set end.kinetic_error=0 --set end.kinetic_warning=1 --set gauge.0.radius=15)
  fi
  "$BIN/ldpm-run" "$tess" --material pipelines/configs/materials/seed.toml \
    --config "$config" -o "$out" -q --threads 2 "${tend[@]}" \
    --set time.estimate=power --set output.no_vtk=true "$@" > /dev/null
  python3 - "$label" "$out/summary.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[2]))
p, t, k = d["peak"], d["timings"], d["knobs"]
beam = d.get("analysis", {}).get("beam_crack") is not None
fp = f"{p['force_N']/1e3:.3f} kN" if beam else f"{p['stress_MPa']:.3f} MPa"
dp = f"{p['displacement_mm']:.4f} mm" if beam else f"{p['strain']:.3e}"
print(f"| {sys.argv[1]} | {d['model']['facets']} | {k['mass_scaling']:g} | {d['time_step']['dt_s']:.3e} | {p['step']} | {fp} | {dp} | {t['per_step_s']*1e3:.1f} | {t['ns_per_facet_step']:.1f} | {t['wall_to_peak_s']/60:.1f} |")
PY
}
if [ "${PEAK:-1}" = 1 ]; then
  echo "### ldpm-run: seed specimens to their peaks at the seed rates (full law, 2 threads)"
  echo
  echo "| specimen, setting | facets | mass scaling | dt (s) | steps to peak | F@P | D@P | ms/step | ns/facet/step | wall to peak (min) |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  peak_row "cube, power step, mass ×16" "$tmp/cube.tess" pipelines/configs/runs/cube_compression.toml --set time.mass_scaling=16 --set end.post_peak_fraction=0.95
  if [ "${PEAK_UNSCALED:-0}" = 1 ]; then
    peak_row "cube, power step" "$tmp/cube.tess" pipelines/configs/runs/cube_compression.toml --set end.post_peak_fraction=0.95
  fi
  if [ "${PEAK_ALL:-0}" = 1 ]; then
    "$BIN/place" -c pipelines/configs/specimens/beam100x100x400.toml -c pipelines/configs/mix/seed.toml "${D0_ARGS[@]}" --seed 1 -q -o "$tmp/beam.particles" > /dev/null
    "$BIN/tessellate" "$tmp/beam.particles" -o "$tmp/beam.tess" -q > /dev/null
    peak_row "beam, power step, mass ×16" "$tmp/beam.tess" pipelines/configs/runs/beam_bending.toml --set time.mass_scaling=16
    "$BIN/place" -c pipelines/configs/specimens/cylinder150x300.toml -c pipelines/configs/mix/seed.toml "${D0_ARGS[@]}" --seed 1 -q -o "$tmp/cyl.particles" > /dev/null
    "$BIN/tessellate" "$tmp/cyl.particles" -o "$tmp/cyl.tess" -q > /dev/null
    peak_row "cylinder, power step, mass ×16" "$tmp/cyl.tess" pipelines/configs/runs/cylinder_compression.toml --set time.mass_scaling=16 --set end.post_peak_fraction=0.95
  fi
  echo
  echo "F@P: nominal stress for compression, load for the beam; D@P: nominal strain, load-point displacement. ms/step and ns/facet/step are averages over the whole run: the compression runs to 95 % of the peak after it, the beam to its config's 70 % (its rising branch dips by more than 5 % in the first elastic oscillations, so a 95 % stop ends it at the first of those, 2.6 kN at step 3154). Goals: the cube under 15 min, at most 100 ns/facet/step. Without mass scaling (PEAK_UNSCALED=1) the run takes 4× the steps; docs/ACCURACY.md measures what mass scaling and rate scaling cost in accuracy."
  echo
fi
if [ "${BENCH_PEERS:-1}" = 0 ]; then
  echo "Yade left out (BENCH_PEERS=0); no peer figure."
  exit 0
fi
if ! smoke && ! command -v yade >/dev/null 2>&1; then
  (apt-get install -y -q yade >/dev/null 2>&1 || (apt-get update -q >/dev/null 2>&1 && apt-get install -y -q yade >/dev/null 2>&1)) || true
fi
if command -v yade >/dev/null 2>&1; then
  line=$(yade -n -x -j1 bench/yade_cpm.py 200 2>/dev/null | grep '^YADE' || true)
  if [ -z "$line" ]; then echo "Yade ran but printed no timing; no peer figure."; exit 0; fi
  read -r _ bodies inter per ns <<<"$line"
  ours=$(python3 - "$tmp/r_elastic_1_scalar.json" "$tmp/r_cusatis_1_avx2.json" <<'PY'
import json, sys
print(" ".join(f"{json.load(open(p))['timings']['ns_per_facet_step']:.1f}" for p in sys.argv[1:]))
PY
)
  read -r el cu <<<"$ours"
  echo "Yade $(dpkg-query -W -f="\${Version}" yade 2>/dev/null) CPM, uniaxial compression, 1 thread: $bodies spheres, $inter interactions, $(python3 -c "print(f'{$per*1e3:.2f}')") ms/step, **$ns ns per interaction per step**. ldpm-run on 1 thread: elastic $el ns, full law $cu ns per facet per step: Yade / ldpm-run = $(python3 -c "print(f'{$ns/$el:.1f}')")× (elastic), $(python3 -c "print(f'{$ns/$cu:.1f}')")× (full law)."
else
  echo "Yade is not installed here; no peer figure."
fi
