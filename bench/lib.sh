# Shared by the bench scripts (sourced, not run).
#
# BENCH_PEERS=0 leaves every peer out (as on a machine without them).
# BENCH_SMOKE=1 runs every script at tiny sizes with one repetition and installs nothing: the
# figures mean nothing, the run proves that each script still works end to end against the
# tools' current JSON (tests/pipeline/tests/bench_scripts.rs). Peers that are already installed
# still run; missing ones leave their columns as "–" and say so in the section.

smoke() { [ "${BENCH_SMOKE:-0}" = 1 ]; }

# build ARGS... : `cargo build --release -q ARGS` (the bench's own examples and the tools), so a
# bench never times a stale binary; BENCH_BUILD=0 skips it when the caller has built them (the
# smoke test runs inside `cargo test`, which has).
build() {
  if [ "${BENCH_BUILD:-1}" != 0 ]; then cargo build --release -q "$@" >&2; fi
}

# peer_python IMPORTS PACKAGES... : the path of a Python that can `import IMPORTS` (a
# comma-separated list), or nothing. Outside smoke runs the pip PACKAGES are installed into
# bench/.venv on first use (bench/venv.sh); an install that fails (no network) leaves the peer
# out with a message on stderr.
peer_python() {
  local imports=$1 py; shift
  [ "${BENCH_PEERS:-1}" = 0 ] && return 0
  if smoke; then
    py="$(dirname "${BASH_SOURCE[0]}")/.venv/bin/python"
    [ -x "$py" ] || return 0
  else
    py=$(bash "$(dirname "${BASH_SOURCE[0]}")/venv.sh") || { echo "bench: no Python venv for the peers" >&2; return 0; }
    if ! "$py" -c "import $imports" 2>/dev/null; then
      "$(dirname "$py")/pip" install -q "$@" >&2 || echo "bench: could not install $*: peer left out" >&2
    fi
  fi
  if "$py" -c "import $imports" 2>/dev/null; then echo "$py"; fi
}

# median of the numbers on stdin (one per line)
median() { sort -g | awk '{a[NR]=$1} END {if (NR) print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }

# peak_rss_kib CMD... : runs CMD (stdout discarded) and prints its peak resident set in KiB, by
# GNU time (a small forking parent; a Python wrapper would add its own pages, which the child
# holds until exec, to the child's peak); prints "-" where GNU time is not installed.
peak_rss_kib() {
  if [ -x /usr/bin/time ]; then
    { /usr/bin/time -f '%M' "$@" >/dev/null; } 2>&1 | tail -1
  else
    "$@" >/dev/null
    echo -
  fi
}
