#!/usr/bin/env bash
# File sizes and write times of the seed cube's outputs (issue 20): the .particles, the .tess,
# tessellate's .vtu, one facet and one node snapshot of ldpm-run, the .npz of the .tess and the
# LDPM-preprocessor export. BEFORE_BIN=DIR adds the same figures for the tools of another build
# (an older writer), measured in the same run. Prints a Markdown section on stdout.
# BENCH_SMOKE=1: d0 = 8 mm.
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/lib.sh
BIN=${BIN:-target/release}
D0_ARGS=()
if smoke; then D0_ARGS=(--d0 8); fi
build -p place -p tessellate -p ldpm-run -p ldpm-formats --bins
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$BIN/place" -c pipelines/configs/specimens/cube150.toml -c pipelines/configs/mix/seed.toml "${D0_ARGS[@]}" --seed 1 -q -o "$tmp/cube.particles" > /dev/null
# seconds of a command's wall time
wall() { python3 - "$@" <<'PY'
import subprocess, sys, time
t = time.perf_counter()
subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL)
print(f"{time.perf_counter() - t:.3f}")
PY
}
measure() { # BIN-DIR LABEL
  local b=$1 d="$tmp/$2"
  mkdir -p "$d"
  "$b/tessellate" "$tmp/cube.particles" -o "$d/cube.tess" --vtk "$d/cube.vtu" --report "$d/tess.json" -q > /dev/null
  # ldpm-run: 1 step with and without its two snapshots (start and end); the difference is
  # the time of writing them
  local args=("$d/cube.tess" --material pipelines/configs/materials/seed.toml --config pipelines/configs/runs/cube_compression.toml -q
    --set time.max_steps=1 --set end.kinetic_error=0 --set end.kinetic_warning=1 --set gauge.0.radius=15)
  local with without
  with=$(wall "$b/ldpm-run" "${args[@]}" -o "$d/run")
  without=$(wall "$b/ldpm-run" "${args[@]}" -o "$d/run_novtk" --set output.no_vtk=true)
  python3 - "$d" "$with" "$without" <<'PY'
import glob, json, os, sys
d, w, wo = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
r = json.load(open(f"{d}/tess.json"))
snap = lambda kind: sorted(glob.glob(f"{d}/run/{kind}_*.vtu"))[-1]
json.dump({
    "tess": [os.path.getsize(f"{d}/cube.tess"), r["write_s"]],
    "vtu": [os.path.getsize(f"{d}/cube.vtu"), r["vtk_s"]],
    "facets": [os.path.getsize(snap("facets")), None],
    "nodes": [os.path.getsize(snap("nodes")), None],
    "snapshots_s": max(w - wo, 0.0) / 2,
    "facets_n": r["report"]["facets"],
}, open(f"{d}/files.json", "w"))
PY
}
measure "$BIN" now
if [ -n "${BEFORE_BIN:-}" ]; then measure "$BEFORE_BIN" before; fi
npz_s=$(wall "$BIN/ldpm-npz" "$tmp/now/cube.tess" -o "$tmp/now/cube.tess.npz")
mkdir -p "$tmp/pre"
pre_s=$(wall "$BIN/tessellate" export "$tmp/now/cube.tess" --ldpm-pre "$tmp/pre/LDPMgeo000" -q)
imp_s=$(wall "$BIN/tessellate" import --ldpm-pre "$tmp/pre" -o "$tmp/pre/back.tess" -q)
echo "### Files of the seed cube (150 mm, d0 = ${D0:-4}, IRPP): sizes and write times"
echo
python3 - "$tmp" "$npz_s" "$pre_s" "$imp_s" "$(du -cb "$tmp"/pre/LDPMgeo000-* | tail -1 | cut -f1)" "$(stat -c %s "$tmp/cube.particles")" <<'PY'
import json, os, sys
tmp, npz_s, pre_s, imp_s, pre_b, part_b = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6])
now = json.load(open(f"{tmp}/now/files.json"))
before = json.load(open(f"{tmp}/before/files.json")) if os.path.exists(f"{tmp}/before/files.json") else None
mb = lambda b: f"{b / 1e6:.1f}"
s = lambda x: "–" if x is None else f"{x:.2f}"
head = "| file | size (MB) | write (s) |" + (" before: size (MB) | before: write (s) |" if before else "")
print(f"{now['facets_n']} facets.")
print()
print(head)
print("|---|---|---|" + ("---|---|" if before else ""))
rows = [("`.particles` (place)", "particles"), ("`.tess`", "tess"), ("tessellate `--vtk` `.vtu`", "vtu"),
        ("facet snapshot `facets_*.vtu`", "facets"), ("node snapshot `nodes_*.vtu`", "nodes")]
for label, k in rows:
    if k == "particles":
        cells = [mb(part_b), "–"]
        prev = ["–", "–"]
    else:
        cells = [mb(now[k][0]), s(now[k][1])]
        prev = [mb(before[k][0]), s(before[k][1])] if before else []
    if k in ("facets", "nodes"):
        cells[1] = "–"
        if before:
            prev[1] = "–"
    print("| " + " | ".join([label] + cells + (prev if before else [])) + " |")
both = f"{now['snapshots_s']:.2f}" + (f" (before: {before['snapshots_s']:.2f})" if before else "")
print(f"| `.tess` as `.npz` (ldpm-npz, whole process) | {mb(os.path.getsize(f'{tmp}/now/cube.tess.npz'))} | {npz_s:.2f} |" + (" – | – |" if before else ""))
print(f"| LDPM-preprocessor export, 6 files (whole process) | {mb(pre_b)} | {pre_s:.2f} |" + (" – | – |" if before else ""))
print()
print(f"One facet and one node snapshot together take {both} s to write (the wall time of a 1-step ldpm-run with its two pairs of snapshots, minus the same run without them, halved). `tessellate import --ldpm-pre` of the export (read, tessellate on its tets, compare with its facets): {imp_s:.2f} s. Write times of the `.tess` and `.vtu` as tessellate's report records them.")
PY
echo
