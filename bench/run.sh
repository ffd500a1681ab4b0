#!/usr/bin/env bash
# `make bench`: every benchmark, one after the other (never two timings at once), written to
# docs/BENCHMARKS.md with the machine and the date. BENCH_OUT writes elsewhere; BENCH_SMOKE=1
# runs every script at tiny sizes (bench/lib.sh; tests/pipeline/tests/bench_scripts.rs);
# BENCH_NOTE adds a line to the header (e.g. which background work was stopped).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${BENCH_OUT:-docs/BENCHMARKS.md}
# runnable tasks now, less the one counting (a 1-min load average lags: it reads high right
# after other work was stopped)
others() { awk '/^procs_running/ {print $2 - 1}' /proc/stat; }
tmp=$(mktemp "$(dirname "$out")/.bench.XXXXXX"); trap 'rm -f "$tmp"' EXIT
{
  echo "# Benchmarks"
  echo
  echo "Written by \`make bench\` (bench/run.sh); do not edit by hand, rerun it. One-off comparisons"
  echo "(a refactor against the build before it, a speed-up's before and after) are dated records in"
  echo "docs/BENCHMARK-RECORDS.md."
  echo
  if [ "${BENCH_SMOKE:-0}" = 1 ]; then
    echo "**BENCH_SMOKE=1: tiny sizes, one repetition; these figures mean nothing.**"
    echo
  fi
  echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "- machine: $(nproc) vCPU, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem:/{print $2}') GiB"
  echo "- toolchain: $(rustc --version)"
  echo "- commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo "- other runnable processes at the start: $(others) (0 when nothing else runs)${BENCH_NOTE:+; $BENCH_NOTE}"
  echo
  for b in bench/rfgen.sh bench/mmed.sh bench/place.sh bench/tessellate.sh bench/ldpm-run.sh bench/files.sh bench/mcstats.sh; do
    if [ -x "$b" ] || [ -f "$b" ]; then
      echo "running $b" >&2
      bash "$b"
      echo
    fi
  done
  echo "Other runnable processes at the end: $(others)."
} > "$tmp"
mv "$tmp" "$out"
echo "wrote $out" >&2
