#!/usr/bin/env bash
# Runs the Python stage MODULE of python/crowdtrack_stages in the stages' environment (made by
# scripts/python-stages-env.sh), replacing this shell, so the launcher's signals reach it.
#   scripts/python-stage.sh opencv_detector {common} --upscale 2      (in a pipeline file)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cache="${CROWDTRACK_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/crowdtrack}"
python="$cache/venv-stages/bin/python"
if [[ $# -lt 1 ]]; then
    echo "usage: $0 MODULE [ARGS...]  (MODULE of python/crowdtrack_stages, e.g. opencv_detector)" >&2
    exit 2
fi
if [[ ! -x "$python" ]]; then
    echo "$0: no Python stage environment at $python: run scripts/python-stages-env.sh first" >&2
    exit 2
fi
module="$1"
shift
export PYTHONPATH="$root/python${PYTHONPATH:+:$PYTHONPATH}"
exec "$python" -m "crowdtrack_stages.$module" "$@"
