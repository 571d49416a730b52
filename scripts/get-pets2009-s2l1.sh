#!/usr/bin/env bash
# Produce the real PETS 2009 S2.L1 View_001 sequence (795 frames, 768x576) as numbered JPEG
# frames plus a crowdtrack sequence manifest, cached outside the repository.
#
# The pixels come from Debian's opencv-doc package, whose vtest.avi is S2.L1 View_001; the
# calibration and annotations are copies of the repository's data/pets2009 beside the frames, so
# the cached sequence depends on no checkout (several clones may share the cache).
# The video itself is kept as $CROWDTRACK_CACHE/vtest.avi (a manifest view may name it with
# `video = ...`). The last line of output is the manifest's path, so callers can do
#   manifest=$(scripts/get-pets2009-s2l1.sh | tail -n 1)
#
# Environment: CROWDTRACK_CACHE (default ${XDG_CACHE_HOME:-$HOME/.cache}/crowdtrack),
#              CROWDTRACK_DATA (default <repo>/data).
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
data=$(cd "${CROWDTRACK_DATA:-$repo/data}" && pwd)
cache=${CROWDTRACK_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/crowdtrack}
out="$cache/pets2009-s2l1"
manifest="$out/sequence.toml"
frames=795
avi_md5=d401fe2028f78dd585e2ade0a0d678c0
deb_version=4.6.0+dfsg-12
calibration="$data/pets2009/calibration/View_001.xml"
annotations="$data/pets2009/annotations/PETS2009-S2L1.xml"

log() { echo "get-pets2009-s2l1: $*" >&2; }
die() { log "error: $*"; exit 1; }

# One run at a time: a second one would rewrite the frames the first is writing or reading.
mkdir -p "$cache"
exec 9>"$cache/.pets2009-s2l1.lock"
flock 9

[ -f "$calibration" ] || die "missing $calibration (the repository's data/ folder; CROWDTRACK_DATA=${CROWDTRACK_DATA:-unset})"
[ -f "$annotations" ] || die "missing $annotations (the repository's data/ folder; CROWDTRACK_DATA=${CROWDTRACK_DATA:-unset})"

as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

write_manifest() {
  mkdir -p "$out"
  cp "$calibration" "$out/View_001.xml.tmp" && mv "$out/View_001.xml.tmp" "$out/View_001.xml"
  cp "$annotations" "$out/PETS2009-S2L1.xml.tmp" && mv "$out/PETS2009-S2L1.xml.tmp" "$out/PETS2009-S2L1.xml"
  cat >"$manifest.tmp" <<TOML
# PETS 2009 S2.L1, View_001 only (the real pixels available here), written by
# scripts/get-pets2009-s2l1.sh. Frames are numbered as in MOTChallenge: frame 1 is video frame 0
# and PETS annotation frame 0.
name = "PETS09-S2L1"
fps = 7.0
first_frame = 1
last_frame = $frames
pedestrian_radius_m = 0.5

[[views]]
name = "View_001"
frames = "$out/View_001/img"
pattern = "{frame:06}.jpg"
calibration = "$out/View_001.xml"
annotations = "$out/PETS2009-S2L1.xml"
TOML
  mv "$manifest.tmp" "$manifest"
}

count_frames() { find "$out/View_001/img" -name '*.jpg' 2>/dev/null | wc -l; }

# The video stays in the cache too: manifests may name it directly (`video = ...`).
if [ -f "$out/.complete" ] && [ "$(count_frames)" -eq "$frames" ] && [ -f "$cache/vtest.avi" ]; then
  write_manifest   # the data may have changed in this checkout; the frames are reused
  log "cached frames in $out/View_001/img"
  echo "$manifest"
  exit 0
fi

if ! command -v ffmpeg >/dev/null 2>&1; then
  log "installing ffmpeg (Debian package)"
  as_root apt-get install -y -qq --no-install-recommends ffmpeg >/dev/null 2>&1 ||
    { as_root apt-get update -qq && as_root apt-get install -y -qq --no-install-recommends ffmpeg >/dev/null; } ||
    die "could not install ffmpeg"
fi

work="$cache/tmp.s2l1.$$"
rm -rf "$work" && mkdir -p "$work"
trap 'rm -rf "$work"' EXIT
avi="$cache/vtest.avi"
if [ ! -f "$avi" ] || [ "$(md5sum "$avi" | cut -d' ' -f1)" != "$avi_md5" ]; then
  log "downloading Debian package opencv-doc ($deb_version, about 96 MB)"
  (cd "$work" && { apt-get download -qq "opencv-doc=$deb_version" 2>/dev/null ||
    { as_root apt-get update -qq && apt-get download -qq "opencv-doc=$deb_version"; } ||
    apt-get download -qq opencv-doc; }) || die "apt-get download opencv-doc failed"
  deb=$(ls "$work"/opencv-doc_*.deb)
  dpkg-deb --fsys-tarfile "$deb" |
    tar -x -C "$work" ./usr/share/doc/opencv-doc/examples/data/vtest.avi ||
    die "vtest.avi not found in $deb"
  mv "$work/usr/share/doc/opencv-doc/examples/data/vtest.avi" "$avi.tmp"
  got=$(md5sum "$avi.tmp" | cut -d' ' -f1)
  [ "$got" = "$avi_md5" ] || die "vtest.avi md5 is $got, expected $avi_md5"
  mv "$avi.tmp" "$avi"
fi

log "decoding $frames frames with ffmpeg"
rm -rf "$out" && mkdir -p "$out/View_001/img"
ffmpeg -nostdin -loglevel error -i "$avi" -fps_mode passthrough -start_number 1 -q:v 2 \
  "$out/View_001/img/%06d.jpg" || die "ffmpeg failed on $avi"
n=$(count_frames)
[ "$n" -eq "$frames" ] || die "ffmpeg wrote $n frames, expected $frames"
write_manifest
touch "$out/.complete"
log "wrote $n frames to $out/View_001/img"
echo "$manifest"
