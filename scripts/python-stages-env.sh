#!/usr/bin/env bash
# Creates (once) the virtual environment Python stages run in, with pinned versions: iceoryx2's
# Python bindings of the same 0.10 line as the Rust crate, OpenCV and numpy. Prints its python.
#   scripts/python-stages-env.sh            # create if missing, print the interpreter's path
# Kept in the crowdtrack cache ($CROWDTRACK_CACHE, else $XDG_CACHE_HOME/crowdtrack, else
# ~/.cache/crowdtrack), outside the repository.
set -euo pipefail
cache="${CROWDTRACK_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/crowdtrack}"
venv="$cache/venv-stages"
pins=("iceoryx2==0.10.0" "opencv-python-headless==4.14.0.94" "numpy==2.2.6")
stamp="$venv/.pins"
if [[ ! -x "$venv/bin/python" || "$(cat "$stamp" 2>/dev/null)" != "${pins[*]}" ]]; then
    rm -rf "$venv"
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check "${pins[@]}" >&2
    echo "${pins[*]}" > "$stamp"
fi
echo "$venv/bin/python"
