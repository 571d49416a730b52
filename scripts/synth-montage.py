# Rendered S2.L2-twin frames beside a real S2.L1 frame, for docs/synth.md.
#   scripts/opencv-python.sh scripts/synth-montage.py TWIN_DIR REAL_FRAME OUT.jpg
import sys
import cv2
import numpy as np
twin, real, out = sys.argv[1], sys.argv[2], sys.argv[3]
frame = 200
tiles = [cv2.imread(real)] + [cv2.imread(f"{twin}/View_00{v}/img/{frame:06d}.jpg") for v in (1, 2, 3)]
labels = ["real: S2.L1 View_001", "rendered: twin View_001", "rendered: twin View_002", "rendered: twin View_003"]
for t, l in zip(tiles, labels):
    cv2.rectangle(t, (0, 0), (330, 34), (0, 0, 0), -1)
    cv2.putText(t, l, (8, 25), cv2.FONT_HERSHEY_SIMPLEX, 0.75, (255, 255, 255), 2, cv2.LINE_AA)
m = np.vstack([np.hstack(tiles[:2]), np.hstack(tiles[2:])])
m = cv2.resize(m, None, fx=0.6, fy=0.6, interpolation=cv2.INTER_AREA)
cv2.imwrite(out, m, [cv2.IMWRITE_JPEG_QUALITY, 82])
