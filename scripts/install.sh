#!/usr/bin/env bash
# Installs `crowdtrack` and every stage binary (detector, frame-tracker, crowd-sim, fuser) into
# one bin folder with `cargo install`, so that the launcher finds the stages beside itself
# (`{bin_dir}` in pipeline files). The installed binaries need nothing from the repository:
# their defaults (the demo's twin, the people model, the multi-view pipeline) are built in.
#   scripts/install.sh                 # into cargo's bin folder (~/.cargo/bin)
#   scripts/install.sh --root DIR      # into DIR/bin
# The five packages share one target folder, so the dependencies are built once.
set -euo pipefail
cd "$(dirname "$0")/.."
root=()
case "${1:-}" in
  --root) [ -n "${2:-}" ] || { echo "install: --root needs a folder" >&2; exit 2; }; root=(--root "$2") ;;
  "") ;;
  *) echo "usage: scripts/install.sh [--root DIR]" >&2; exit 2 ;;
esac
scripts/lib/system-packages.sh
source scripts/lib/target-dir.sh
target="$(cargo_target_dir)"
for package in . detector frame-tracker crowd-sim fuser; do
  cargo install --locked --force --path "$package" --target-dir "$target" "${root[@]}"
done
