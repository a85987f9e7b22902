#!/usr/bin/env bash
# The optimisers' quality floors measured over their seeds twice: with numpy's and numba's dispatch
# for this CPU, and with AVX-512 off and numba's generic CPU (the kernels a CPU without AVX-512 runs).
# Usage: scripts/floors.sh [CASE...] (names from test/floors.py); prints one JSON line per case and dispatch.
set -euo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-.venv/bin/python}
echo "# native dispatch"
"$python" test/floors.py "$@"
echo "# baseline dispatch (NPY_DISABLE_CPU_FEATURES='X86_V4 AVX512_ICL', NUMBA_CPU_NAME=generic)"
NPY_DISABLE_CPU_FEATURES='X86_V4 AVX512_ICL' NUMBA_CPU_NAME=generic "$python" test/floors.py "$@"
