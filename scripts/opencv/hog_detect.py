"""OpenCV 4.x's detectMultiScale on a folder of frames, written as `detector detect --json` writes
its output (JSON lines `{"frame": N, "boxes": [[x, y, w, h, score], ...]}`), with the same
settings: default people model, hitThreshold 0, winStride 8, padding 0, scale 1.05,
groupThreshold 2, pixel-duplication upscale, boxes in the frame's own pixels.

    scripts/opencv-python.sh scripts/opencv/hog_detect.py --frames DIR [--every N] [--upscale K]
        [--threads T] [--rgb] [--last-frame N] --out FILE

With --rgb the frames are given to OpenCV in RGB order, as a pipeline stage receives them from
the launcher (tests/python_stages.rs compares the opencv_detector stage with this plain loop).
"""

import argparse
import json
import re
from pathlib import Path

import cv2

ap = argparse.ArgumentParser()
ap.add_argument("--frames", required=True)
ap.add_argument("--every", type=int, default=1)
ap.add_argument("--upscale", type=int, default=1)
ap.add_argument("--threads", type=int, default=1)
ap.add_argument("--rgb", action="store_true")
ap.add_argument("--last-frame", type=int)
ap.add_argument("--out", required=True)
ap.add_argument("--model", default=str(Path(__file__).resolve().parents[3] / "shared/data/opencv/hog_default_people.yml"))
a = ap.parse_args()

cv2.setNumThreads(a.threads)
hog = cv2.HOGDescriptor(a.model)
hog.setSVMDetector(hog.svmDetector)
files = sorted(p for p in Path(a.frames).iterdir() if p.suffix.lower() in (".jpg", ".jpeg", ".png"))[:: a.every]
with open(a.out, "w") as out:
    for i, p in enumerate(files):
        digits = re.sub(r"\D", "", p.stem)
        frame = int(digits) if digits else i + 1
        if a.last_frame is not None and frame > a.last_frame:
            break
        img = cv2.imread(str(p), cv2.IMREAD_COLOR)
        if a.rgb:
            img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
        if a.upscale != 1:
            img = cv2.resize(img, None, fx=a.upscale, fy=a.upscale, interpolation=cv2.INTER_NEAREST)
        rects, weights = hog.detectMultiScale(img, hitThreshold=0, winStride=(8, 8), padding=(0, 0), scale=1.05, groupThreshold=2)
        s = 1.0 / a.upscale
        boxes = [[float(r[0]) * s, float(r[1]) * s, float(r[2]) * s, float(r[3]) * s, float(w)]
                 for r, w in zip(rects, weights.ravel() if len(rects) else [])]
        out.write(json.dumps({"frame": frame, "boxes": boxes}) + "\n")
