#!/usr/bin/env bash
# Creates (once) the virtual environment Python stages run in, with pinned versions: iceoryx2's
# Python bindings of the same 0.10 line as the Rust crate, OpenCV and numpy. Prints its python.
#   scripts/python-stages-env.sh            # create if missing, print the interpreter's path
# Kept in the crowdtrack cache ($CROWDTRACK_CACHE, else $XDG_CACHE_HOME/crowdtrack, else
# ~/.cache/crowdtrack), outside the repository.
set -euo pipefail
source "$(dirname "$0")/lib/venv.sh"
pinned_venv venv-stages "iceoryx2==0.10.0" "opencv-python-headless==4.14.0.94" "numpy==2.2.6"
