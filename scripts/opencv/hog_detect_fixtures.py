"""Writes detector/tests/fixtures/opencv/hog_detect_multiscale.json: OpenCV 4.14's
detectMultiScale (default people model, hitThreshold 0, winStride 8x8, padding 0, scale 1.05,
groupThreshold 2, one thread) on real S2.L1 View_001 frames at native size and upscaled 2x
(pixel duplication, INTER_NEAREST), for the detector's multi-scale tests.

Needs the S2.L1 frames (scripts/get-pets2009-s2l1.sh). Run:
    scripts/opencv-python.sh scripts/opencv/hog_detect_fixtures.py
"""

import json
import os
import time
from pathlib import Path

import cv2

root = Path(__file__).resolve().parents[2]
cache = Path(os.environ.get("CROWDTRACK_CACHE", Path.home() / ".cache/crowdtrack"))
frames = cache / "pets2009-s2l1/View_001/img"
hog = cv2.HOGDescriptor(str(root.parent / "shared/data/opencv/hog_default_people.yml"))
hog.setSVMDetector(hog.svmDetector)
cv2.setNumThreads(1)

cases = []
for frame, upscale in [(1, 1), (201, 1), (401, 1), (601, 1), (101, 2), (501, 2)]:
    img = cv2.imread(str(frames / f"{frame:06d}.jpg"), cv2.IMREAD_COLOR)
    if upscale != 1:
        # Pixel duplication: the one upscale both sides reproduce bit for bit.
        img = cv2.resize(img, None, fx=upscale, fy=upscale, interpolation=cv2.INTER_NEAREST)
    t = time.perf_counter()
    rects, weights = hog.detectMultiScale(img, hitThreshold=0, winStride=(8, 8), padding=(0, 0), scale=1.05, groupThreshold=2)
    ms = (time.perf_counter() - t) * 1e3
    cases.append({"frame": frame, "upscale": upscale, "ms": ms,
                  "boxes": [[int(v) for v in r] for r in rects],
                  "scores": [float(w) for w in (weights.ravel() if len(rects) else [])]})
    print(f"frame {frame} x{upscale}: {len(rects)} boxes in {ms:.0f} ms")
out = root / "detector/tests/fixtures/opencv/hog_detect_multiscale.json"
out.write_text(json.dumps({"opencv": cv2.__version__, "cases": cases}, indent=1) + "\n")
print(f"wrote {out}")
