#!/usr/bin/env bash
# Can the detector find the rendered people? Renders the S2.L2 twin (S2.L2's real motion through
# the real calibrations of views 1-3) and, for training, a different synthetic sequence (an
# ORCA crowd of 50 through the same calibrations, another seed); trains a model on the latter
# with `detector train`; then detects in the twin's three views with OpenCV's default model and
# with the trained one, and reports per view precision and recall of the people at least half
# visible, in the image (Caltech protocol: standardised boxes, IoU >= 0.5) and on the ground
# plane (feet within 1 m), at 2x and 3x upscale. Detections are suppressed with NMS on the
# smaller box's area (0.8): groupRectangles merges or drops neighbours in a crowd this dense.
#   scripts/synth-detectability.sh [FRAMES] [EVERY]   (default: all 436 frames, every 4th)
set -euo pipefail
frames="${1:-436}"
every="${2:-4}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
source "$root/scripts/lib/target-dir.sh"
data="$root/data/pets2009"
cargo build --release -q --workspace
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cal="$data/calibration/View_001.xml,$data/calibration/View_002.xml,$data/calibration/View_003.xml"
"$release"/crowdtrack synth --from-gt "$data/mot/PETS09-S2L2/gt/gt.txt" --calibrations "$cal" \
    --frames "$frames" --seed 1 --out "$tmp/twin" --json > "$tmp/twin.json"
"$release"/crowdtrack synth --crowd 50 --area 20 --calibrations "$cal" --frames 300 --seed 2 \
    --out "$tmp/train" --json > /dev/null
train_args=()
for v in View_001 View_002 View_003; do
    train_args+=(--frames "$tmp/train/$v/img" --annotations "$tmp/train/$v/gt.txt")
done
"$release"/detector train "${train_args[@]}" --every 4 --mine-every 4 --min-visibility 0.5 \
    --out "$tmp/model.yml" > /dev/null 2>&1
printf '%-9s %-8s %7s %6s %9s %7s | %-22s | %-22s\n' view model upscale frames detections people "image P / R (IoU 0.5)" "ground P / R (1 m)"
for v in View_001 View_002 View_003; do
  for upscale in 2 3; do
    for model in default trained; do
        opt=()
        [ "$model" = trained ] && opt=(--model "$tmp/model.yml")
        "$release"/detector detect "${opt[@]}" --frames "$tmp/twin/$v/img" --upscale "$upscale" --every "$every" \
            --nms 0.8 --nms-overlap min-area --json --out "$tmp/det.jsonl" 2>/dev/null
        "$release"/detector evaluate --detections "$tmp/det.jsonl" --annotations "$tmp/twin/$v/gt.txt" \
            --iou 0.5 --min-visibility 0.5 --json > "$tmp/image.json"
        "$release"/detector evaluate --detections "$tmp/det.jsonl" --annotations "$tmp/twin/$v/gt.txt" \
            --calibration "$tmp/twin/$v/calibration.xml" --foot 0.875 --min-visibility 0.5 --json > "$tmp/ground.json"
        python3 - "$v" "$model" "$upscale" "$tmp/image.json" "$tmp/ground.json" <<'PY'
import json, sys
i, g = json.load(open(sys.argv[4])), json.load(open(sys.argv[5]))
print(f"{sys.argv[1]:<9} {sys.argv[2]:<8} {sys.argv[3] + 'x':>7} {i['frames']:>6} {i['detections']:>9} {i['people']:>7} | "
      f"{i['precision']:>9.3f} / {i['recall']:<10.3f} | {g['precision']:>9.3f} / {g['recall']:<10.3f}")
PY
    done
  done
done
