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
# pip install, quiet, retried: a download cut short by the network is tried again (three
# rounds, each resuming downloads up to 20 times where pip can) before the set-up fails with
# pip's message.
RESUME=()
pip_install() {
    local round out
    for round in 1 2 3; do
        if out=$(python -m pip install -q "${RESUME[@]}" "$@" 2>&1); then
            printf '%s\n' "$out" | grep -v -e "^WARNING: Location" -e "^$" || true
            return 0
        fi
        echo "setup: pip install $* failed (round $round of 3); retrying" >&2
        sleep $((round * 10))
    done
    printf '%s\n' "$out" >&2
    echo "setup: error: pip install $* failed three times (see pip's message above)" >&2
    return 1
}
pip_install --upgrade pip
if python -m pip install --help | grep -q -- "--resume-retries"; then  # pip >= 25.1
    RESUME=(--resume-retries 20)
fi
# torch first, pinned to the CPU build that lies on this machine's disk: a bare `torch` (or
# anything that depends on it) would pull a multi-GB CUDA build.
python -c "import torch" 2>/dev/null || pip_install torch==2.13.0
pip_install -e ".[all]"
python -c "import torch, uav_chase_env, stable_baselines3; print('setup ok: torch', torch.__version__)"
# Compile the Numba kernels now (cached on disk), so that no timed run pays for it.
python -m uav_chase_env.core.numba_kernels.warmup
