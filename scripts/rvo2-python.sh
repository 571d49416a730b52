#!/usr/bin/env bash
# Runs a Python script with pyrvo 0.4.3 (the RVO2 2.0.3 C++ library with Python bindings), in a
# virtual environment kept in the crowdtrack cache (created on first use).
#   scripts/rvo2-python.sh scripts/rvo2/make_fixtures.py
set -euo pipefail
cache="${CROWDTRACK_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/crowdtrack}"
venv="$cache/venv-rvo"
if ! "$venv/bin/python" -c 'import pyrvo' 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet pyrvo==0.4.3 "numpy==2.2.*"
fi
exec "$venv/bin/python" "$@"
