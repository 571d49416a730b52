"""Writes detector/tests/fixtures/opencv/: 64x128 windows cut from real PETS 2009 S2.L1 frames
(PNG, lossless, so Rust reads exactly the pixels OpenCV saw) and OpenCV's HOGDescriptor
`compute` of each, colour and grey, with the default people-detector parameters.

Needs the S2.L1 frames (scripts/get-pets2009-s2l1.sh). Run:
    scripts/opencv-python.sh scripts/opencv/hog_fixtures.py
"""

import json
import os
from pathlib import Path

import cv2
import numpy as np

root = Path(__file__).resolve().parents[2]
cache = Path(os.environ.get("CROWDTRACK_CACHE", Path.home() / ".cache/crowdtrack"))
frames = cache / "pets2009-s2l1/View_001/img"
out = root / "detector/tests/fixtures/opencv"
out.mkdir(parents=True, exist_ok=True)
hog = cv2.HOGDescriptor(str(root.parent / "shared/data/opencv/hog_default_people.yml"))

# (frame, x, y): windows on people, on background and at the image border.
windows = [(1, 280, 100), (100, 380, 160), (200, 120, 300), (300, 0, 0), (400, 704, 448), (500, 500, 250), (600, 33, 201), (700, 640, 90)]
cases = []
for k, (frame, x, y) in enumerate(windows):
    img = cv2.imread(str(frames / f"{frame:06d}.jpg"), cv2.IMREAD_COLOR)
    crop = np.ascontiguousarray(img[y : y + 128, x : x + 64])
    name = f"window{k}.png"
    cv2.imwrite(str(out / name), crop)
    back = cv2.imread(str(out / name), cv2.IMREAD_COLOR)
    assert (back == crop).all()
    grey = cv2.cvtColor(back, cv2.COLOR_BGR2GRAY)
    cases.append(
        {
            "image": name,
            "source": f"S2.L1 View_001 frame {frame} at ({x}, {y})",
            "colour": [float(f"{v:.7g}") for v in hog.compute(back).ravel()],
            "grey": [float(f"{v:.7g}") for v in hog.compute(grey).ravel()],
            "grey_pixels": grey.ravel().tolist(),
        }
    )
# Single-scale SVM scores of every window (detect with no threshold) on a crop with people.
img = cv2.imread(str(frames / "000150.jpg"), cv2.IMREAD_COLOR)
crop = np.ascontiguousarray(img[150:406, 200:520])
cv2.imwrite(str(out / "scene.png"), crop)
assert (cv2.imread(str(out / "scene.png"), cv2.IMREAD_COLOR) == crop).all()
locations, weights = hog.detect(crop, hitThreshold=-1000.0, winStride=(8, 8), padding=(0, 0))
detect = {"image": "scene.png", "source": "S2.L1 View_001 frame 150, x 200-520, y 150-406",
          "locations": [[int(x), int(y)] for x, y in np.asarray(locations).reshape(-1, 2)],
          "scores": [float(f"{w:.7g}") for w in np.asarray(weights).ravel()]}
(out / "hog_detect.json").write_text(json.dumps(detect) + "\n")
print(f"{len(detect['scores'])} window scores, max {max(detect['scores']):.3f}")
# The pyramid's resize (INTER_LINEAR_EXACT) of the scene at two of detectMultiScale's scales.
for scale in (1.05, 1.05**7):
    size = (round(crop.shape[1] / scale), round(crop.shape[0] / scale))
    small = cv2.resize(crop, size, interpolation=cv2.INTER_LINEAR_EXACT)
    cv2.imwrite(str(out / f"scene_{size[0]}x{size[1]}.png"), small)
(out / "hog_compute.json").write_text(json.dumps({"opencv": cv2.__version__, "cases": cases}) + "\n")
print(f"wrote {len(cases)} windows to {out} (OpenCV {cv2.__version__})")
