#!/usr/bin/env bash
# The statistics job of a campaign (after every array task succeeded): mcstats over all runs.
# Submitted by pipelines/slurm/submit.sh:  stats.sh MAKEFILE [MAKE_VARIABLES...]
#SBATCH --job-name=ldpm-stats
set -euo pipefail
makefile=$1
shift
missing=$(make --no-print-directory -s -f "$makefile" "$@" campaign-list-missing | wc -l)
if [ "$missing" -gt 0 ]; then
  echo "stats.sh: $missing runs are still missing; resubmit with pipelines/slurm/submit.sh" >&2
  exit 1
fi
exec make --no-print-directory -f "$makefile" "$@" THREADS="${SLURM_CPUS_PER_TASK:-1}" campaign-stats campaign-study-stats
