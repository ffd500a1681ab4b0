#!/usr/bin/env bash
# Creates bench/.venv with the benchmark peers (numpy, scikit-image, scipy, meshio) once and
# prints the path of its python. Peers are installed here, never by CI.
set -euo pipefail
cd "$(dirname "$0")"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv >&2
fi
if ! .venv/bin/python -c 'import numpy, meshio' 2>/dev/null; then
  .venv/bin/pip install -q numpy meshio >&2
fi
echo "$PWD/.venv/bin/python"
