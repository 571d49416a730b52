#!/usr/bin/env bash
# Runs a Python script with opencv-python-headless 4.x, in a virtual environment kept in the
# crowdtrack cache (created on first use).
#   scripts/opencv-python.sh scripts/opencv/homography_fixtures.py
set -euo pipefail
cache="${CROWDTRACK_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/crowdtrack}"
venv="$cache/venv-opencv"
if ! "$venv/bin/python" -c 'import cv2' 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet "opencv-python-headless==4.14.*" "numpy==2.2.*"
fi
exec "$venv/bin/python" "$@"
