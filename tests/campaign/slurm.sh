#!/usr/bin/env bash
# The Slurm test: starts a single-node Slurm on localhost (tests/campaign/slurm_cluster.sh),
# submits a tiny campaign through pipelines/slurm/submit.sh (a job array of 4 realizations
# and the dependent mcstats job), waits for it, checks the statistics and stops the cluster.
#
#   tests/campaign/slurm.sh WORKDIR [BIN]
#
# Exit status 0 passed, 1 failed, 77 skipped (this machine cannot run Slurm; the reason is
# printed).
set -euo pipefail
work=${1:?usage: slurm.sh WORKDIR [BIN]}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=${2:-$root/target/release}
mkdir -p "$work"
work=$(cd "$work" && pwd)
cluster="$work/cluster"
set +e
conf=$("$root/tests/campaign/slurm_cluster.sh" start "$cluster")
status=$?
set -e
[ "$status" = 0 ] || exit "$status"
trap '"$root/tests/campaign/slurm_cluster.sh" stop "$cluster"' EXIT
eval "$conf"
out="$work/campaign"
knobs=(BIN="$bin" OUT="$out" GEOMETRIES=cube SCHEMES="irpp pggf-r" A_VALUES=3.0 REPS=2 SS_REPS=0
  SCALE=0.15 D0=5 DA=6 SPEED=20 FIELD_N=32 VTK=no CURVE_EVERY=20)
cd "$root"
ids=$(timeout 300 pipelines/slurm/submit.sh --partition ci --time 00:05:00 --mem 500M \
  --stats-time 00:05:00 --stats-mem 500M --job-name ldpm-ci --wait -- "${knobs[@]}")
array=$(echo "$ids" | head -1)
fail() {
  echo "slurm.sh: FAILED: $*" >&2
  ls -l "$out/slurm/logs" >&2 || true
  tail -n 20 "$out"/slurm/logs/* >&2 || true
  exit 1
}
[ "$(echo "$ids" | wc -l)" = 2 ] || fail "expected two job ids, got: $ids"
[ -f "$out/stats/stats.json" ] || fail "no $out/stats/stats.json"
n=$(ls "$out"/slurm/logs/"${array}"_*.out 2>/dev/null | wc -l)
[ "$n" = 4 ] || fail "expected 4 array task logs, found $n"
for r in irpp/r001 irpp/r002 pggf-r_a3.0/r001 pggf-r_a3.0/r002; do
  [ -f "$out/runs/cube/$r/summary.json" ] || fail "no run $r"
done
grep -q '"n": 2' "$out/stats/stats.json" || fail "stats.json has no group of 2 runs"
[ -f "$out/stats/fig5_cube_irpp.png" ] || fail "no Figure 5 chart"
# a resubmission finds nothing to run and only redoes the statistics job
ids=$(timeout 120 pipelines/slurm/submit.sh --partition ci --time 00:05:00 --mem 500M \
  --stats-mem 500M --job-name ldpm-ci --wait -- "${knobs[@]}")
[ "$(echo "$ids" | wc -l)" = 1 ] || fail "a resubmission of a finished campaign submitted an array: $ids"
echo "slurm.sh: passed (array job $array, 4 tasks, statistics in $out/stats)"
