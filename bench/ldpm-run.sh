#!/usr/bin/env bash
# ldpm-run benchmark: facet throughput (elastic and full law) on the tessellated seed cube
# (150 mm, d0 = 4, IRPP), per-step time and peak memory, beside Yade's CPM model (cost per
# interaction per step) in the same run. Prints a Markdown section on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release}
STEPS=${STEPS:-300}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$BIN/place" -c pipelines/configs/specimens/cube150.toml -c pipelines/configs/mix/seed.toml --seed 1 -q -o "$tmp/cube.particles" > /dev/null
"$BIN/tessellate" "$tmp/cube.particles" -o "$tmp/cube.tess" -q > /dev/null
sed 's/^vtk_every = 0/vtk_every = 0\nno_vtk = true/' pipelines/configs/runs/cube_compression.toml > "$tmp/run.toml"
sed 's/^law = "cusatis"/law = "elastic"/' pipelines/configs/materials/seed.toml > "$tmp/elastic.toml"
row() { # law-file threads
  local out="$tmp/r_$1_$2"
  local rss
  rss=$( { /usr/bin/time -f '%M' "$BIN/ldpm-run" "$tmp/cube.tess" --material "$3" --config "$tmp/run.toml" \
           -o "$out" --threads "$2" -q --json > "$out.json"; } 2>&1 | tail -1)
  python3 - "$1" "$2" "$rss" "$out.json" <<'PY'
import json, sys
law, threads, rss, path = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
d = json.load(open(path))
f = d["model"]["facets"]
t = d["timings"]
print(f"| {law} | {threads} | {f} | {d['steps']} | {t['per_step_s']*1e3:.1f} | {t['ns_per_facet_step']:.1f} | {rss/1024:.0f} | {rss*1024/f:.0f} |")
PY
}
DT=$("$BIN/ldpm-run" "$tmp/cube.tess" --material "$tmp/elastic.toml" --config "$tmp/run.toml" -o "$tmp/probe" --t-end 1e-9 -q --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["time_step"]["dt_s"])')
TEND=$(python3 -c "print($DT * $STEPS)")
sed -i "s/^t_end = .*/t_end = $TEND/" "$tmp/run.toml"
echo "### ldpm-run facet throughput (seed cube 150 mm, d0 = 4, IRPP; $STEPS steps)"
echo
echo "| law | threads | facets | steps | ms/step | ns/facet/step | peak RSS (MiB) | bytes/facet |"
echo "|---|---|---|---|---|---|---|---|"
row elastic 1 "$tmp/elastic.toml"
row elastic 2 "$tmp/elastic.toml"
row cusatis 1 pipelines/configs/materials/seed.toml
row cusatis 2 pipelines/configs/materials/seed.toml
echo
echo "Wall time of the step loop only (setup, the stable-step estimate and file I/O excluded); peak RSS of the whole process, no VTK snapshots."
echo
if ! command -v yade >/dev/null 2>&1; then
  (apt-get install -y -q yade >/dev/null 2>&1 || (apt-get update -q >/dev/null 2>&1 && apt-get install -y -q yade >/dev/null 2>&1)) || true
fi
if command -v yade >/dev/null 2>&1; then
  line=$(yade -n -x -j1 bench/yade_cpm.py 200 2>/dev/null | grep '^YADE' || true)
  if [ -z "$line" ]; then echo "Yade ran but printed no timing; no peer figure."; exit 0; fi
  read -r _ bodies inter per ns <<<"$line"
  ours=$(python3 - "$tmp/r_elastic_1.json" "$tmp/r_cusatis_1.json" <<'PY'
import json, sys
print(" ".join(f"{json.load(open(p))['timings']['ns_per_facet_step']:.1f}" for p in sys.argv[1:]))
PY
)
  read -r el cu <<<"$ours"
  echo "Yade $(dpkg-query -W -f="\${Version}" yade 2>/dev/null) CPM, uniaxial compression, 1 thread: $bodies spheres, $inter interactions, $(python3 -c "print(f'{$per*1e3:.2f}')") ms/step, **$ns ns per interaction per step**. ldpm-run on 1 thread: elastic $el ns, full law $cu ns per facet per step: Yade / ldpm-run = $(python3 -c "print(f'{$ns/$el:.1f}')")× (elastic), $(python3 -c "print(f'{$ns/$cu:.1f}')")× (full law)."
else
  echo "Yade could not be installed here; no peer figure."
fi
