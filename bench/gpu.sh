#!/usr/bin/env bash
# The GPU figures (about 8 min on one GPU): bench/gpu.py's record in bench/results/gpu.json, then
# the docs' tables. .venv's torch is the CPU build, so this runs with a Python whose torch has
# CUDA and which has the project's dependencies (PYTHON, python3 by default).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
"$PYTHON" -c "import sys, torch; sys.exit(0 if torch.cuda.is_available() else 'bench/gpu.sh: $PYTHON has no CUDA torch')"
PYTHONPATH=src "$PYTHON" bench/gpu.py "$@"
PYTHONPATH=src "$PYTHON" bench/report.py
