#!/usr/bin/env bash
# tessellate benchmark: our Delaunay on 100k uniform random points and on an LDPM-like 100k
# set (face grids + random interior) beside CGAL (pip `cgal`, Delaunay_triangulation_3) and
# TetGen (apt `tetgen`) on the same points in the same run, as ratios; then the full
# tessellation (Delaunay, facets, cells, .tess written) of the seed cube and cylinder.
# Prints a Markdown section on stdout. Knobs: N (points, default 100000), REPS (default 5),
# SEED_CUBE / SEED_CYLINDER (a `place` output to use instead of the synthetic stand-ins).
# BENCH_SMOKE=1: 2,000 points, one run, nothing installed (bench/lib.sh). A peer that is not
# there leaves its columns as "–".
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/lib.sh
BIN=${BIN:-target/release}
if smoke; then N=${N:-2000}; REPS=${REPS:-1}; fi
N=${N:-100000}
REPS=${REPS:-5}
build -p tessellate --bins --example tessellate_bench
EX=$BIN/examples/tessellate_bench
# the peers' driver needs only the standard library; CGAL comes from the venv when it is there
PY=$(peer_python CGAL.CGAL_Triangulation_3 cgal)
[ -n "$PY" ] || PY=python3
if ! smoke && [ "${BENCH_PEERS:-1}" != 0 ] && ! command -v tetgen >/dev/null; then
  { apt-get update -qq && apt-get install -y -qq tetgen; } >&2 || echo "could not install tetgen" >&2
fi
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$EX" gen "$tmp" "$N" 2>&1 >/dev/null | sed 's/^/  /' >&2

echo "### tessellate: Delaunay tetrahedralization"
echo
echo "| point set | points | ours median (s) | ours tets | CGAL (s) | CGAL tets | ours / CGAL | TetGen (s) | TetGen tets | ours / TetGen |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for set in random ldpm; do
  ours=$("$EX" delaunay "$tmp/$set.node" "$REPS")
  if [ "${BENCH_PEERS:-1}" = 0 ]; then
    peers='{"cgal_s": null, "cgal_tets": null, "tetgen_s": null, "tetgen_tets": null, "tetgen_timer": "wall", "cgal_version": null}'
  else
    peers=$("$PY" bench/tessellate_peers.py "$tmp/$set.node" "$(smoke && echo 1 || echo 3)")
  fi
  python3 - "$set" "$ours" "$peers" <<'PYEOF'
import json, sys
name = {"random": "uniform random (unit cube)", "ldpm": "LDPM-like (face grids + interior)"}[sys.argv[1]]
o, p = json.loads(sys.argv[2]), json.loads(sys.argv[3])
f = lambda x: "–" if x is None else f"{x:.3f}"
r = lambda a, b: "–" if b is None else f"{a / b:.2f}"
print(f"| {name} | {o['points']} | {o['median_s']:.3f} | {o['tets']} | {f(p['cgal_s'])} | {p['cgal_tets'] or '–'} | "
      f"{r(o['median_s'], p['cgal_s'])} | {f(p['tetgen_s'])} | {p['tetgen_tets'] or '–'} | {r(o['median_s'], p['tetgen_s'])} |")
PYEOF
  last_peers=$peers
done
echo
python3 - "$last_peers" <<'PYEOF'
import json, sys
p = json.loads(sys.argv[1])
cgal = ("not installed here" if p["cgal_s"] is None else
        f"{p['cgal_version']}: `Delaunay_triangulation_3.insert(list)` from Python (point conversion excluded), median of 3")
if p["tetgen_s"] is None:
    tetgen = "not installed here"
else:
    timer = "its own Delaunay timer" if p["tetgen_timer"] == "internal" else "process wall time, file reading included"
    tetgen = f"`tetgen -VNF` ({timer}), median of 3"
print(f"Ours: `tetrahedralize` (BRIO/Hilbert order, exact predicates + SoS), median of the runs, 1 thread. "
      f"CGAL {cgal}. TetGen: {tetgen}. Ratios below 1 mean we are faster.")
PYEOF
echo

echo "### tessellate: seed specimens end to end"
echo
echo "| specimen | nodes | tets | facets | Delaunay (s) | facets + cells (s) | tessellate() (s) | process wall, load + save (s) | .tess size (MiB) |"
echo "|---|---|---|---|---|---|---|---|---|"
for spec in cube cylinder; do
  var="SEED_$(echo "$spec" | tr a-z A-Z)"
  input=${!var:-$tmp/seed-$spec.particles}
  python3 - "$BIN/tessellate" "$input" "$tmp/$spec.tess" "$spec" "$(smoke && echo 1 || echo 3)" <<'PYEOF'
import json, os, statistics, subprocess, sys, time
exe, inp, out, name, runs = *sys.argv[1:5], int(sys.argv[5])
walls, reps = [], []
for _ in range(runs):
    t0 = time.perf_counter()
    r = subprocess.run([exe, inp, "-o", out, "--json", "-q"], capture_output=True, text=True, check=True)
    walls.append(time.perf_counter() - t0)
    reps.append(json.loads(r.stdout)["report"])
i = sorted(range(runs), key=lambda k: walls[k])[runs // 2]
rep = reps[i]
t = rep["timings"]
label = {"cube": "cube 150 mm", "cylinder": "cylinder Ø150 × 300 mm"}[name]
print(f"| {label} | {rep['nodes']} | {rep['tets']} | {rep['facets']} | {t['delaunay']:.3f} | {t['facets']:.3f} | "
      f"{t['total']:.3f} | {statistics.median(walls):.3f} | {os.path.getsize(out) / 2**20:.1f} |")
PYEOF
done
echo
echo "Inputs: \`SEED_CUBE\`/\`SEED_CYLINDER\` when set (a \`place\` output), otherwise synthetic stand-ins from"
echo "\`tessellate_bench gen\` (d_0 = 4 mm, d_a = 18 mm, Fuller n = 0.5, particle volume fraction 0.37,"
echo "surface grid spacing 6 mm). Median of $(smoke && echo 1 || echo 3) runs of the \`tessellate\` binary, all threads."
