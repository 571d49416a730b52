#!/usr/bin/env bash
# The README's first command: builds every stage (release), renders the first 120 frames of a
# twin of PETS 2009 S2.L2 (its real motion through the real calibrations of views 1-3, nothing
# downloaded), runs the whole multi-view pipeline on it (HOG detector and frame tracker per view,
# ORCA crowd simulator, fuser: separate processes over shared memory), prints the latency table
# and the ground-plane scores, and draws pictures into runs/demo/pictures.
# Arguments go to `crowdtrack demo` (see `crowdtrack demo --help`), e.g. --frames 436 --out DIR.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/lib/system-packages.sh
cargo build --release --workspace --locked
exec target/release/crowdtrack demo "$@"
