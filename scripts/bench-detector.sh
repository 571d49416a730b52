#!/usr/bin/env bash
# Our HOG detector against OpenCV's detectMultiScale on the same real S2.L1 frames, same
# settings (default people model, scale 1.05, stride 8, padding 0, groupThreshold 2), same
# thread counts (cv2.setNumThreads), in the same run.
#   scripts/bench-detector.sh [COUNT] [REPEAT]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
count="${1:-10}"
repeat="${2:-3}"
cd "$root"
manifest="$(scripts/get-pets2009-s2l1.sh | tail -n 1)"
frames="$(dirname "$manifest")/View_001/img"
cargo build --release -q -p detector
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
target/release/detector bench --frames "$frames" --count "$count" --repeat "$repeat" --json > "$tmp/ours.json"
scripts/opencv-python.sh scripts/opencv/hog_bench.py --frames "$frames" --count "$count" --repeat "$repeat" > "$tmp/opencv.json"
python3 - "$tmp/ours.json" "$tmp/opencv.json" <<'PY'
import json, sys
ours, theirs = (json.load(open(p)) for p in sys.argv[1:3])
print(f"{'size':>10} {'threads':>7} {'OpenCV fps':>11} {'ours fps':>9} {'ratio':>6} {'boxes/frame (OpenCV, ours)':>28}")
for o, t in zip(ours, theirs):
    assert (o["width"], o["threads"]) == (t["width"], t["threads"])
    print(f"{o['width']}x{o['height']:<4} {o['threads']:>7} {t['fps']:>11.2f} {o['fps']:>9.2f} {o['fps'] / t['fps']:>5.2f}x "
          f"{t['boxes_per_frame']:>14.1f} {o['boxes_per_frame']:>6.1f}")
PY
