"""OpenCV 4.x's detectMultiScale on the same frames and settings as `detector bench`: the same
evenly spaced frames, pixel-duplication upscale (INTER_NEAREST), cv2.setNumThreads per setting,
median of --repeat runs per frame. Prints JSON rows like `detector bench --json`.

    scripts/opencv-python.sh scripts/opencv/hog_bench.py --frames DIR [--count 10] [--repeat 3]
        [--upscale 1,2] [--threads 1,2] [--model FILE]
"""

import argparse
import json
import time
from pathlib import Path

import cv2

ap = argparse.ArgumentParser()
ap.add_argument("--frames", required=True)
ap.add_argument("--count", type=int, default=10)
ap.add_argument("--repeat", type=int, default=3)
ap.add_argument("--upscale", default="1,2")
ap.add_argument("--threads", default="1,2")
ap.add_argument("--model", default=str(Path(__file__).resolve().parents[3] / "shared/data/opencv/hog_default_people.yml"))
a = ap.parse_args()

files = sorted(p for p in Path(a.frames).iterdir() if p.suffix.lower() in (".jpg", ".jpeg", ".png"))
count = max(1, min(a.count, len(files)))
picked = [files[i * len(files) // count] for i in range(count)]
frames = [cv2.imread(str(p), cv2.IMREAD_COLOR) for p in picked]
hog = cv2.HOGDescriptor(a.model)
hog.setSVMDetector(hog.svmDetector)
rows = []
for k in [int(v) for v in a.upscale.split(",")]:
    images = [f if k == 1 else cv2.resize(f, None, fx=k, fy=k, interpolation=cv2.INTER_NEAREST) for f in frames]
    for threads in [int(v) for v in a.threads.split(",")]:
        cv2.setNumThreads(threads)
        total, boxes = 0.0, 0
        for img in images:
            times = []
            for _ in range(max(1, a.repeat)):
                t = time.perf_counter()
                rects, _ = hog.detectMultiScale(img, hitThreshold=0, winStride=(8, 8), padding=(0, 0), scale=1.05, groupThreshold=2)
                times.append((time.perf_counter() - t) * 1e3)
            times.sort()
            total += times[len(times) // 2]
            boxes += len(rects)
        ms = total / len(images)
        rows.append({"width": images[0].shape[1], "height": images[0].shape[0], "upscale": k, "threads": threads,
                     "frames": len(images), "ms_per_frame": ms, "fps": 1e3 / ms, "boxes_per_frame": boxes / len(images)})
print(json.dumps(rows, indent=1))
