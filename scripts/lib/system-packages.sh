#!/usr/bin/env bash
# Debian packages the build needs beyond the Rust toolchain: the pictures and charts draw text
# with the system's fonts (plotters' `ttf`: fontconfig and FreeType at build and run time, and a
# font), and ffmpeg writes the demo's videos and decodes video inputs. Installs what is missing
# with apt. Sourced or run.
set -euo pipefail

system_packages_log() { echo "system-packages: $*" >&2; }
system_packages_as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

ensure_system_packages() {
  local need=()
  command -v pkg-config >/dev/null 2>&1 || need+=(pkg-config)
  if command -v pkg-config >/dev/null 2>&1; then
    pkg-config --exists fontconfig || need+=(libfontconfig1-dev)
    pkg-config --exists freetype2 || need+=(libfreetype-dev)
  else
    need+=(libfontconfig1-dev libfreetype-dev)
  fi
  [ -n "$(fc-list 2>/dev/null | head -n 1)" ] || need+=(fonts-dejavu-core)
  command -v ffmpeg >/dev/null 2>&1 || need+=(ffmpeg)
  [ ${#need[@]} -eq 0 ] && return 0
  system_packages_log "installing ${need[*]} (Debian packages)"
  system_packages_as_root apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null 2>&1 ||
    { system_packages_as_root apt-get update -qq &&
      system_packages_as_root apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null; } ||
    { system_packages_log "error: could not install ${need[*]}"; return 1; }
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  ensure_system_packages
fi
