#!/usr/bin/env bash
# One realization of a campaign (a Slurm array task): builds the run target on line
# SLURM_ARRAY_TASK_ID + 1 of the task list, with its chain field → particles → tessellation
# → run. Submitted by pipelines/slurm/submit.sh:  task.sh MAKEFILE TASKLIST [MAKE_VARIABLES...]
#SBATCH --job-name=ldpm-run
set -euo pipefail
makefile=$1 tasks=$2
shift 2
: "${SLURM_ARRAY_TASK_ID:?task.sh runs as a Slurm array task (see pipelines/slurm/submit.sh)}"
target=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" "$tasks")
[ -n "$target" ] || { echo "task.sh: no line $((SLURM_ARRAY_TASK_ID + 1)) in $tasks" >&2; exit 2; }
echo "task.sh: $target on $(hostname) with ${SLURM_CPUS_PER_TASK:-1} CPUs" >&2
exec make --no-print-directory -f "$makefile" "$@" THREADS="${SLURM_CPUS_PER_TASK:-1}" "$target"
