#!/bin/sh
# One case of a speed-against-accuracy study (pipelines/accuracy.mk):
#   case.sh DIR X SERIES REALIZATION COMMAND [ARGS...]
# runs COMMAND (usually `sh -c '...'`) with its output in DIR/stdout.txt and DIR/stderr.txt,
# then writes DIR/case.json: {"x", "series", "realization", "exit", "wall_s", "message"}.
# A failing command is data, not an error (a study marks where a method fails), so this
# script exits 0 once case.json is written; case.json is written last, atomically.
set -u
dir=$1 x=$2 series=$3 real=$4
shift 4
mkdir -p "$dir"
t0=$(date +%s.%N)
"$@" > "$dir/stdout.txt" 2> "$dir/stderr.txt"
code=$?
t1=$(date +%s.%N)
wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }')
msg=$(tail -n 1 "$dir/stderr.txt" | tr -d '\r' | sed 's/\\/\\\\/g; s/"/\\"/g' | cut -c1-400)
printf '{"x": %s, "series": "%s", "realization": %s, "exit": %s, "wall_s": %s, "message": "%s"}\n' \
  "$x" "$series" "$real" "$code" "$wall" "$msg" > "$dir/case.json.tmp"
mv "$dir/case.json.tmp" "$dir/case.json"
