#!/usr/bin/env bash
# Sets up .venv (scripts/setup.sh) and runs the test suite; extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
export SDL_VIDEODRIVER=dummy MPLBACKEND=Agg
python -m pytest -q -p no:cacheprovider "$@"
