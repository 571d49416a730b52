#!/usr/bin/env bash
# The test suite, as CI runs it: fetch the real PETS 2009 S2.L1 frames (cached), check the
# committed py-motmetrics fixtures against py-motmetrics itself, then every Rust test.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
scripts/get-pets2009-s2l1.sh >/dev/null
scripts/compare-motmetrics.sh --check
cargo test --workspace --locked "$@"
