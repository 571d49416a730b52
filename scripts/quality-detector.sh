#!/usr/bin/env bash
# Detection quality on real S2.L1 View_001 frames for our detector and OpenCV's, same frames and
# settings: foot points (bottom centres) on the ground plane through the View_001 calibration,
# matched to the annotated people within 1 m; precision and recall at native size and 2x.
# Foot points are taken at the box bottom (foot 1.0) and at 0.875 of its height: the default
# people model's 64x128 window has 16 pixels of margin below the feet.
# Both detectors read the same pixels: the chosen JPEG frames are decoded once by OpenCV
# (libjpeg) and written as lossless PNG, since JPEG decoders differ in the last bit.
#   scripts/quality-detector.sh [EVERY]      (default: every 16th frame)
set -euo pipefail
source "$(dirname "$0")/lib/detector-setup.sh"
every="${1:-16}"
printf '%-8s %-7s %-5s %7s %9s %7s %8s %10s %9s\n' detector upscale foot frames detections people precision recall "dist (m)"
mkdir "$tmp/png"
scripts/opencv-python.sh - "$frames" "$every" "$tmp/png" <<'PY'
import sys
from pathlib import Path
import cv2
src, every, dst = Path(sys.argv[1]), int(sys.argv[2]), Path(sys.argv[3])
for p in sorted(src.glob("*.jpg"))[::every]:
    cv2.imwrite(str(dst / (p.stem + ".png")), cv2.imread(str(p), cv2.IMREAD_COLOR))
PY
frames="$tmp/png"
for k in 1 2; do
    "$release"/detector detect --frames "$frames" --upscale "$k" --json --out "$tmp/ours-$k.jsonl" 2>/dev/null
    scripts/opencv-python.sh scripts/opencv/hog_detect.py --frames "$frames" --upscale "$k" --threads 2 --out "$tmp/opencv-$k.jsonl"
    for foot in 1.0 0.875; do
        for who in opencv ours; do
            "$release"/detector evaluate --detections "$tmp/$who-$k.jsonl" --annotations "$data/annotations/PETS2009-S2L1.xml" \
                --calibration "$data/calibration/View_001.xml" --dist 1.0 --foot "$foot" --json > "$tmp/q.json"
            python3 - "$who" "$k" "$foot" "$tmp/q.json" <<'PY'
import json, sys
q = json.load(open(sys.argv[4]))
print(f"{sys.argv[1]:<8} {sys.argv[2]:<7} {sys.argv[3]:<5} {q['frames']:>7} {q['detections']:>9} {q['people']:>7} {q['precision']:>8.3f} {q['recall']:>10.3f} {q['mean_matched_distance']:>9.3f}")
PY
        done
    done
done
