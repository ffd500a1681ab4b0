#!/usr/bin/env bash
# `make bench`: every benchmark, one after the other (never two timings at once), written to
# docs/BENCHMARKS.md with the machine and the date.
set -euo pipefail
cd "$(dirname "$0")/.."
out=docs/BENCHMARKS.md
tmp=$(mktemp); trap 'rm -f "$tmp"' EXIT
{
  echo "# Benchmarks"
  echo
  echo "Written by \`make bench\` (bench/run.sh); do not edit by hand, rerun it."
  echo
  echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "- machine: $(nproc) vCPU, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem:/{print $2}') GiB"
  echo "- toolchain: $(rustc --version)"
  echo "- commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo
  for b in bench/rfgen.sh bench/mmed.sh bench/place.sh bench/tessellate.sh bench/ldpm-run.sh bench/mcstats.sh; do
    if [ -x "$b" ] || [ -f "$b" ]; then
      echo "running $b" >&2
      bash "$b"
      echo
    fi
  done
} > "$tmp"
mv "$tmp" "$out"
echo "wrote $out" >&2
