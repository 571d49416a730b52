#!/usr/bin/env bash
# The README's first command: installs the Debian packages the build and the pictures need (fonts,
# ffmpeg), builds every stage (release), then runs `crowdtrack demo`: renders the first 120
# frames of a twin of PETS 2009 S2.L2 (its real motion through the real calibrations of views
# 1-3, built into the binary; nothing is downloaded), runs the whole multi-view pipeline on it
# (HOG detector and frame tracker per view, ORCA crowd simulator, fuser: separate processes over
# shared memory), prints the latency table and the ground-plane scores, and draws pictures.
# Arguments go to `crowdtrack demo` (see `crowdtrack demo --help`), e.g. --frames 436 --out DIR.
# Works wherever cargo puts its builds (CARGO_TARGET_DIR, build.target-dir): it asks cargo.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/lib/system-packages.sh
cargo build --release --workspace --locked
source scripts/lib/target-dir.sh
[ -x "$release/crowdtrack" ] || { echo "demo: no crowdtrack in $release after the build" >&2; exit 1; }
exec "$release/crowdtrack" demo "$@"
