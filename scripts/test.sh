#!/usr/bin/env bash
# The test suite, as CI runs it: the Debian packages the build needs (fonts for pictures), the
# real PETS 2009 S2.L1 frames (cached), the committed py-motmetrics fixtures checked against
# py-motmetrics itself, the Python stages' environment (iceoryx2, OpenCV; cached), then every
# Rust test.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
scripts/lib/system-packages.sh
scripts/get-pets2009-s2l1.sh >/dev/null
scripts/compare-motmetrics.sh --check
scripts/python-stages-env.sh >/dev/null
cargo test --workspace --locked "$@"
