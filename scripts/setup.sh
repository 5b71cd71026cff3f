#!/usr/bin/env bash
# Creates .venv (if missing) and installs the CPU torch wheel, then the project with all extras.
# Idempotent: a second run only checks what is installed. Needs only python3 (3.11) on the PATH.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PY" -m venv .venv
fi
. .venv/bin/activate
python -m pip install -q --upgrade pip 2>&1 | grep -v "^WARNING: Location" || true
# torch first, pinned to the CPU build that lies on this machine's disk: a bare `torch` (or
# anything that depends on it) would pull a multi-GB CUDA build.
python -c "import torch" 2>/dev/null || python -m pip install -q torch==2.13.0 2>&1 | grep -v "^WARNING: Location" || true
python -m pip install -q -e ".[all]" 2>&1 | grep -v "^WARNING: Location" || true
python -c "import torch, uav_chase_env, stable_baselines3; print('setup ok: torch', torch.__version__)"
# Compile the Numba kernels now (cached on disk), so that no timed run pays for it.
python -m uav_chase_env.core.numba_kernels.warmup
