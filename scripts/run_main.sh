#!/usr/bin/env bash
# Sets up .venv and runs the main job: the paper's controller beside the other classical
# policies and the shipped learned agent on the hover task; prints the comparison table.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
python -m baselines.evaluate --env HoverChase-v0 \
    --policy paper kalman naive train/pretrained/HoverChase-v0 \
    --episodes "${EPISODES:-20}" --seed "${SEED:-1000}" "$@"
