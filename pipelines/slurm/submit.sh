#!/usr/bin/env bash
# Submits a campaign (pipelines/paper.mk by default) to Slurm: one array task per missing
# realization (each task runs `make` for its run target, i.e. its chain field → particles →
# tessellation → run), then a job that runs mcstats once every task has succeeded.
#
#   pipelines/slurm/submit.sh [OPTIONS] [-- MAKE_VARIABLES...]
#   pipelines/slurm/submit.sh --partition compute --time 04:00:00 --mem 4G --cpus 8 -- REPS=20
#
# Run it from the folder the campaign's OUT is relative to (the jobs start there). The
# binaries (BIN, default target/release) and OUT must be on a file system the compute nodes
# see. Resubmitting after failures or a time-out submits only the runs still missing.
# Prints the job ids (array, then statistics) on stdout.
set -euo pipefail

usage() {
  cat <<'USAGE'
Usage: pipelines/slurm/submit.sh [OPTIONS] [-- MAKE_VARIABLES...]

Options (defaults in brackets):
  --makefile FILE      campaign makefile [pipelines/paper.mk next to this script]
  --partition NAME     Slurm partition of all jobs [the cluster's default]
  --account NAME       Slurm account [none]
  --time T             time limit of one realization task, Slurm format [04:00:00]
  --mem M              memory of one realization task, e.g. 4G [4G]
  --cpus N             CPUs per realization task (= ldpm-run threads) [1]
  --max-parallel N     at most N tasks running at once (array %N) [no limit]
  --stats-time T       time limit of the statistics job [00:30:00]
  --stats-mem M        memory of the statistics job [2G]
  --job-name NAME      job name prefix [ldpm]
  --sbatch-arg ARG     extra sbatch argument for every job (repeatable), e.g. --sbatch-arg=--qos=short
  --wait               wait until the statistics job has ended; exit with its status
  --dry-run            print the sbatch commands instead of submitting
  -h, --help           this help
MAKE_VARIABLES are the campaign's knobs (REPS=…, OUT=…, GEOMETRIES=…); see docs/pipelines.md.
USAGE
}

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
makefile="$(cd "$here/.." && pwd)/paper.mk"
partition="" account="" time_task="04:00:00" mem_task="4G" cpus=1 max_parallel=""
time_stats="00:30:00" mem_stats="2G" name="ldpm" wait_stats=0 dry=0
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --makefile) makefile=$2; shift 2 ;;
    --partition) partition=$2; shift 2 ;;
    --account) account=$2; shift 2 ;;
    --time) time_task=$2; shift 2 ;;
    --mem) mem_task=$2; shift 2 ;;
    --cpus) cpus=$2; shift 2 ;;
    --max-parallel) max_parallel=$2; shift 2 ;;
    --stats-time) time_stats=$2; shift 2 ;;
    --stats-mem) mem_stats=$2; shift 2 ;;
    --job-name) name=$2; shift 2 ;;
    --sbatch-arg=*) extra+=("${1#--sbatch-arg=}"); shift ;;
    --sbatch-arg) extra+=("$2"); shift 2 ;;
    --wait) wait_stats=1; shift ;;
    --dry-run) dry=1; shift ;;
    -h|--help) usage; exit 0 ;;
    --) shift; break ;;
    *) echo "submit.sh: unknown option '$1' (make variables go after --); see --help" >&2; exit 2 ;;
  esac
done
knobs=("$@")
for k in "${knobs[@]}"; do
  case "$k" in
    *=*) ;;
    *) echo "submit.sh: '$k' after -- is not a make variable (NAME=VALUE)" >&2; exit 2 ;;
  esac
done
case "$cpus" in ''|*[!0-9]*|0) echo "submit.sh: --cpus $cpus: give a positive integer" >&2; exit 2 ;; esac
if [ -n "$max_parallel" ]; then
  case "$max_parallel" in *[!0-9]*|0) echo "submit.sh: --max-parallel $max_parallel: give a positive integer" >&2; exit 2 ;; esac
fi
[ -f "$makefile" ] || { echo "submit.sh: $makefile: no such makefile (--makefile)" >&2; exit 2; }
if [ "$dry" = 0 ]; then
  command -v sbatch >/dev/null || { echo "submit.sh: sbatch not found: run this on a Slurm login node (or use --dry-run)" >&2; exit 2; }
fi

mk() { make --no-print-directory -s -f "$makefile" "${knobs[@]}" "$@"; }
out=$(mk campaign-print-OUT)
bin=$(mk campaign-print-BIN)
for t in rfgen place tessellate ldpm-run mcstats; do
  [ -x "$bin/$t" ] || { echo "submit.sh: $bin/$t missing: build first (cargo build --release --workspace --bins) or set BIN=" >&2; exit 2; }
done

# Shared inputs (knob stamp, scaled configs, gradient fields) are built here, once, so that
# no two tasks build the same file.
if [ "$dry" = 1 ]; then
  echo "make -f $makefile ${knobs[*]} campaign-prepare" >&2
else
  mk campaign-prepare >&2
fi
slurm_dir="$out/slurm"
mkdir -p "$slurm_dir/logs"
tasks="$slurm_dir/tasks.$(date +%Y%m%d-%H%M%S).$$.txt"
mk campaign-list-missing > "$tasks"
n=$(wc -l < "$tasks")
echo "submit.sh: $n realizations to run ($(mk campaign-count))" >&2

common=(--parsable --chdir="$PWD")
[ -n "$partition" ] && common+=(--partition="$partition")
[ -n "$account" ] && common+=(--account="$account")
common+=("${extra[@]}")
run() {
  if [ "$dry" = 1 ]; then
    printf '%q ' "$@" >&2; echo >&2
    echo "DRYRUN"
  else
    "$@"
  fi
}

dep=()
if [ "$n" -gt 0 ]; then
  array="0-$((n - 1))${max_parallel:+%$max_parallel}"
  array_id=$(run sbatch "${common[@]}" --job-name="$name-runs" --array="$array" \
    --time="$time_task" --mem="$mem_task" --cpus-per-task="$cpus" --ntasks=1 \
    --output="$slurm_dir/logs/%A_%a.out" \
    "$here/task.sh" "$makefile" "$tasks" "${knobs[@]}")
  array_id=${array_id%%;*}
  echo "$array_id"
  dep=(--dependency="afterok:$array_id" --kill-on-invalid-dep=yes)
fi
wait_arg=()
[ "$wait_stats" = 1 ] && wait_arg=(--wait)
set +e
stats_id=$(run sbatch "${common[@]}" "${dep[@]}" "${wait_arg[@]}" --job-name="$name-stats" \
  --time="$time_stats" --mem="$mem_stats" --cpus-per-task=1 --ntasks=1 \
  --output="$slurm_dir/logs/%j.stats.out" \
  "$here/stats.sh" "$makefile" "${knobs[@]}")
status=$?
set -e
echo "${stats_id%%;*}"
if [ "$wait_stats" = 1 ]; then
  if [ "$status" -ne 0 ]; then
    echo "submit.sh: the statistics job did not succeed (status $status); logs in $slurm_dir/logs/" >&2
  else
    echo "submit.sh: done; statistics in $out/stats/" >&2
  fi
  exit "$status"
fi
[ "$status" -eq 0 ] || exit "$status"
