"""Writes shared/tests/fixtures/opencv/homography.json: point pairs and the homography
OpenCV's findHomography (method 0: all points, normalised DLT then Levenberg-Marquardt, no
RANSAC) estimates from them, for crowdtrack's Homography::estimate to be compared with."""

import json
from pathlib import Path

import cv2
import numpy as np

root = Path(__file__).resolve().parents[2]
out = root / "shared/tests/fixtures/opencv/homography.json"
rng = np.random.default_rng(7)

# An image-to-ground-like mapping (pixels to metres), as a PETS view's inverse homography.
H_true = np.array([[0.021, -0.004, -6.5], [0.0015, 0.049, -9.2], [0.00002, 0.0011, 1.0]])


def apply(h, pts):
    p = np.c_[pts, np.ones(len(pts))] @ h.T
    return p[:, :2] / p[:, 2:]


cases = []
for name, n, noise in (("four-exact", 4, 0.0), ("twenty-noisy", 20, 0.05), ("hundred-noisy", 100, 0.2)):
    src = rng.uniform([0, 150], [768, 576], (n, 2)).round(3)
    dst = (apply(H_true, src) + rng.normal(0, noise, (n, 2))).round(6)
    h, _ = cv2.findHomography(src, dst, 0)
    cases.append({"name": name, "source": src.tolist(), "target": dst.tolist(), "opencv": (h / h[2, 2]).tolist()})

out.parent.mkdir(parents=True, exist_ok=True)
out.write_text(json.dumps({"opencv": cv2.__version__, "cases": cases}, indent=1) + "\n")
print(f"wrote {out} (OpenCV {cv2.__version__})")
