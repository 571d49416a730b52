#!/usr/bin/env bash
# Our HOG detector against OpenCV's detectMultiScale on the same real S2.L1 frames, same
# settings (default people model, scale 1.05, stride 8, padding 0, groupThreshold 2), same
# thread counts (cv2.setNumThreads), in the same run; ours both on the full pyramid (what
# OpenCV scores) and with the calibration-aware plan from View_001's calibration (windows a
# standing person can fill). Each setting is measured for all in alternation, ROUNDS times, and
# the best round of each is kept: on a shared, noisy machine the fastest run is the one least
# disturbed.
#   scripts/bench-detector.sh [COUNT] [REPEAT] [ROUNDS]
set -euo pipefail
source "$(dirname "$0")/lib/detector-setup.sh"
count="${1:-10}"
repeat="${2:-3}"
rounds="${3:-3}"
for k in 1 2; do
    for t in 1 2; do
        for r in $(seq "$rounds"); do
            "$release"/detector bench --frames "$frames" --count "$count" --repeat "$repeat" --upscale "$k" --threads "$t" --calibration "$data/calibration/View_001.xml" --json > "$tmp/ours-$k-$t-$r.json"
            scripts/opencv-python.sh scripts/opencv/hog_bench.py --frames "$frames" --count "$count" --repeat "$repeat" --upscale "$k" --threads "$t" > "$tmp/opencv-$k-$t-$r.json"
        done
    done
done
python3 - "$tmp" "$rounds" <<'PY'
import json, sys
tmp, rounds = sys.argv[1], int(sys.argv[2])
print(f"{'size':>10} {'threads':>7} {'OpenCV fps':>11} {'ours fps':>9} {'ratio':>6} {'plan fps':>9} {'ratio':>6}   rounds (OpenCV / ours / plan fps)")
for k in (1, 2):
    for t in (1, 2):
        rows = [json.load(open(f"{tmp}/ours-{k}-{t}-{r}.json")) for r in range(1, rounds + 1)]
        ours = [next(x for x in rs if x["mode"] == "full") for rs in rows]
        plan = [next(x for x in rs if x["mode"] == "plan") for rs in rows]
        cv = [json.load(open(f"{tmp}/opencv-{k}-{t}-{r}.json"))[0] for r in range(1, rounds + 1)]
        bo, bp, bc = (max(o["fps"] for o in xs) for xs in (ours, plan, cv))
        assert ours[0]["boxes_per_frame"] > 0 and plan[0]["boxes_per_frame"] > 0 and cv[0]["boxes_per_frame"] > 0
        detail = ", ".join(f"{c['fps']:.1f}/{o['fps']:.1f}/{p['fps']:.1f}" for o, p, c in zip(ours, plan, cv))
        print(f"{ours[0]['width']:>5}x{ours[0]['height']:<4} {t:>7} {bc:>11.2f} {bo:>9.2f} {bo / bc:>5.2f}x {bp:>9.2f} {bp / bc:>5.2f}x   {detail}")
PY
