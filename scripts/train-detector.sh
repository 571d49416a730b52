#!/usr/bin/env bash
# Trains a people model on real S2.L1 View_001 frames 1-400 (PETS frames 0-399) with
# `detector train`, then measures it and OpenCV's default model on frames 401-795 (every 4th,
# upscaled 2x): foot points (0.875 of the box height) on the ground plane within 1 m of the
# annotated people. OpenCV itself also loads the trained file and detects with it.
#   scripts/train-detector.sh [OUT_MODEL]
set -euo pipefail
source "$(dirname "$0")/lib/detector-setup.sh"
model="${1:-$root/target/s2l1-trained.yml}"
"$release"/detector train --frames "$frames" --annotations "$data/annotations/PETS2009-S2L1.xml" \
    --first 1 --last 400 --upscale 2 --out "$model"
mkdir "$tmp/test"
for f in $(seq 401 4 795); do cp "$frames/$(printf %06d "$f").jpg" "$tmp/test/"; done
"$release"/detector detect --frames "$tmp/test" --upscale 2 --json --out "$tmp/default.jsonl" 2>/dev/null
"$release"/detector detect --frames "$tmp/test" --upscale 2 --model "$model" --json --out "$tmp/trained.jsonl" 2>/dev/null
"$release"/detector detect --frames "$tmp/test" --upscale 2 --model "$model" --hit-threshold -0.3 --json --out "$tmp/trained-0.3.jsonl" 2>/dev/null
scripts/opencv-python.sh scripts/opencv/hog_detect.py --frames "$tmp/test" --upscale 2 --threads 2 --model "$model" --out "$tmp/opencv-trained.jsonl"
printf '%-26s %7s %10s %7s %9s %7s %9s\n' model frames detections people precision recall "dist (m)"
for who in default trained trained-0.3 opencv-trained; do
    "$release"/detector evaluate --detections "$tmp/$who.jsonl" --annotations "$data/annotations/PETS2009-S2L1.xml" \
        --calibration "$data/calibration/View_001.xml" --dist 1.0 --foot 0.875 --json > "$tmp/q.json"
    python3 - "$who" "$tmp/q.json" <<'PY'
import json, sys
q = json.load(open(sys.argv[2]))
name = {"default": "OpenCV default model", "trained": "trained S2.L1 1-400", "trained-0.3": "trained, hit threshold -0.3",
        "opencv-trained": "trained, run by OpenCV"}[sys.argv[1]]
print(f"{name:<26} {q['frames']:>7} {q['detections']:>10} {q['people']:>7} {q['precision']:>9.3f} {q['recall']:>7.3f} {q['mean_matched_distance']:>9.3f}")
PY
done
