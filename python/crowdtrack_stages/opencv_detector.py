"""``opencv-detector``: the detector role filled by OpenCV's own HOG people detector.

Per frame of its view it runs ``cv2.HOGDescriptor.detectMultiScale`` (the default people
model, OpenCV's defaults: hitThreshold 0, winStride 8, padding 0, scale 1.05, groupThreshold 2)
on the frame read in place from shared memory (a read-only numpy view; ``--upscale K``
duplicates pixels first, as the Rust detector's ``--upscale`` does), and publishes the boxes in
the frame's own pixels on the view's detections stream, and a confidence map.

OpenCV returns grouped boxes, not a score per window, so the map holds each box's confidence
(the Rust detector's logistic of its score around the hit threshold, temperature 0.5) in the
3x3 cells around its foot point and 0 elsewhere: sparser than the Rust detector's map, which
has the best score of every window whose foot falls in a cell.
"""

import math

import numpy as np

from . import runtime
from .messages import NO_PIXELS, PixelFormat, Stamps, StreamKind, monotonic_ns

EXAMPLES = """examples:
  # in a pipeline file (pipelines/multiview-opencv-detector.toml):
  command = "{pipeline_dir}/../scripts/python-stage.sh opencv_detector {common} --upscale 2"
  # help
  scripts/python-stage.sh opencv_detector --help
"""


def parse_args(argv=None):
    ap = runtime.stage_parser(
        "The detector role filled by OpenCV's HOGDescriptor.detectMultiScale (a Python stage).", EXAMPLES
    )
    ap.add_argument("--upscale", type=int, default=1, help="duplicate pixels by this factor first (default 1)")
    ap.add_argument("--hit-threshold", type=float, default=0.0, help="SVM score a window needs (default 0)")
    ap.add_argument("--win-stride", type=int, default=8, help="window stride in pixels (default 8)")
    ap.add_argument("--scale", type=float, default=1.05, help="pyramid scale step (default 1.05)")
    ap.add_argument("--group-threshold", type=int, default=2, help="OpenCV's grouping (0: none; default 2)")
    ap.add_argument("--cell-px", type=int, default=8, help="frame pixels per confidence-map cell (default 8)")
    ap.add_argument("--temperature", type=float, default=0.5, help="logistic temperature of the map (default 0.5)")
    ap.add_argument(
        "--threads",
        type=int,
        default=1,
        help="OpenCV threads (default 1: OpenCV's multi-threaded detectMultiScale is not reproducible)",
    )
    ap.add_argument("--model", help="an OpenCV HOG model file (default: OpenCV's people detector)")
    ap.add_argument(
        "--raise-after",
        type=int,
        metavar="N",
        help="raise an error after N frames (for testing how a failing stage is reported)",
    )
    a = ap.parse_args(argv)
    checks = [
        (1 <= a.upscale <= 8, "--upscale must be 1-8"),
        (a.win_stride in (8, 16, 24, 32), "--win-stride must be a multiple of the 8-pixel block stride, 8-32"),
        (1.0 < a.scale <= 2.0, "--scale must be in (1, 2]"),
        (0 <= a.group_threshold <= 100, "--group-threshold must be 0-100"),
        (1 <= a.cell_px <= 64, "--cell-px must be 1-64"),
        (a.temperature > 0 and math.isfinite(a.temperature), "--temperature must be a positive number"),
        (math.isfinite(a.hit_threshold), "--hit-threshold must be a number"),
        (a.threads is None or 1 <= a.threads <= 256, "--threads must be 1-256"),
    ]
    for ok, why in checks:
        if not ok:
            ap.error(why)
    return a


def frame_problem(width: int, height: int, pixel_format: int, stride: int, length: int):
    """Why a frame cannot be used, or None (the Rust detector's rules)."""
    if pixel_format == NO_PIXELS:
        return "no pixels (the launcher could not decode this frame)"
    if pixel_format != PixelFormat.RGB8:
        return f"pixel format {pixel_format} is not packed RGB8"
    if width == 0 or height == 0:
        return f"empty {width}x{height} frame"
    if stride != 3 * width:
        return f"rows of {stride} bytes for {width} pixels (padded rows are not supported)"
    if length != stride * height:
        return f"{length} bytes for a {width}x{height} frame of {stride * height} bytes (truncated or wrong size)"
    return None


class OpenCvHog:
    """OpenCV's detector with the stage's settings: ``detect(rgb)`` gives boxes and scores."""

    def __init__(self, a):
        import cv2

        self.cv2 = cv2
        self.a = a
        if a.model:
            self.hog = cv2.HOGDescriptor(a.model)
            if self.hog.svmDetector is None or len(self.hog.svmDetector) == 0:
                raise runtime.StageError(f"{a.model}: no SVM detector in the model")
            self.hog.setSVMDetector(self.hog.svmDetector)
        else:
            self.hog = cv2.HOGDescriptor()
            self.hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())

    def detect(self, rgb: np.ndarray):
        """Boxes (n x 4, frame pixels, top-left corner) and scores (n) of one RGB frame."""
        a, cv2 = self.a, self.cv2
        img = rgb if a.upscale == 1 else cv2.resize(rgb, None, fx=a.upscale, fy=a.upscale, interpolation=cv2.INTER_NEAREST)
        rects, weights = self.hog.detectMultiScale(
            img,
            hitThreshold=a.hit_threshold,
            winStride=(a.win_stride, a.win_stride),
            padding=(0, 0),
            scale=a.scale,
            groupThreshold=a.group_threshold,
        )
        if len(rects) == 0:
            return np.zeros((0, 4), np.float32), np.zeros(0, np.float32)
        boxes = np.asarray(rects, np.float32).reshape(-1, 4) / a.upscale
        return boxes, np.asarray(weights, np.float32).reshape(-1)


def confidence_map(boxes, scores, width: int, height: int, a) -> np.ndarray:
    """The stage's confidence map: each box's logistic confidence in the 3x3 cells around its
    foot point (the larger where boxes meet), 0 elsewhere."""
    cells = np.zeros(((height + a.cell_px - 1) // a.cell_px, (width + a.cell_px - 1) // a.cell_px), np.float32)
    for (x, y, w, h), s in zip(boxes, scores):
        c = 1.0 / (1.0 + math.exp(-(float(s) - a.hit_threshold) / a.temperature))
        cx, cy = int((x + w / 2) // a.cell_px), int((y + h) // a.cell_px)
        y0, y1 = max(cy - 1, 0), min(cy + 2, cells.shape[0])
        x0, x1 = max(cx - 1, 0), min(cx + 2, cells.shape[1])
        if y0 < y1 and x0 < x1:
            np.maximum(cells[y0:y1, x0:x1], c, out=cells[y0:y1, x0:x1])
    return cells


def stage(connect) -> None:
    a = parse_args()
    import cv2

    cv2.setNumThreads(a.threads)
    detector = OpenCvHog(a)
    rt = connect(a)
    view = rt.view
    frames = rt.inbox(StreamKind.FRAMES, view)
    detections = rt.outbox(StreamKind.DETECTIONS, view, 64)
    confidence = rt.outbox(StreamKind.CONFIDENCE, view, 96 * 72)
    rt.ready()
    counts = {"handled": 0, "bad": 0}

    def send(frame, boxes, scores, cells, stamps):
        def fill_detections(_, records):
            if len(boxes):
                records["x"], records["y"] = boxes[:, 0], boxes[:, 1]
                records["w"], records["h"] = boxes[:, 2], boxes[:, 3]
                records["score"], records["id"] = scores, -1

        def fill_map(header, records):
            header.height, header.width = cells.shape
            header.cell_px = float(a.cell_px)
            if records is not None:
                records[:] = cells.reshape(-1)

        detections.send(frame, len(boxes), stamps, fill_detections)
        confidence.send(frame, cells.size, stamps, fill_map)

    def on_wake(_):
        while (msg := frames.receive()) is not None:
            h = msg.header
            frame = h.stream.frame
            if msg.is_end():
                detections.send_end(frame)
                confidence.send_end(frame)
                return runtime.FINISH
            start = monotonic_ns()
            rt.arrived(frames, msg)
            pixels = msg.array()
            why = frame_problem(h.width, h.height, h.pixel_format, h.stride, len(pixels))
            if why is None:
                boxes, scores = detector.detect(pixels.reshape(h.height, h.width, 3))
                cells = confidence_map(boxes, scores, h.width, h.height, a)
            else:
                counts["bad"] += 1
                print(f"{a.stage_name}: frame {frame}: {why}; skipped ({counts['bad']} bad so far)", flush=True)
                boxes, scores, cells = np.zeros((0, 4), np.float32), np.zeros(0, np.float32), np.zeros((0, 0), np.float32)
            stamps = Stamps(h.stream.stamps.source_ns, msg.received_ns, start, monotonic_ns(), 0)
            send(frame, boxes, scores, cells, stamps)
            rt.work(frame, start, monotonic_ns())
            del msg, pixels
            counts["handled"] += 1
            if a.raise_after is not None and counts["handled"] >= a.raise_after:
                raise RuntimeError(f"--raise-after {a.raise_after}: raising as asked after frame {frame}")
        return runtime.CONTINUE

    outcome = rt.run([frames], on_wake)
    if counts["bad"]:
        print(f"{a.stage_name}: {counts['bad']} bad frame(s) skipped", flush=True)
    # A malformed frame arrives without pixels, so "bad" counts it already.
    rt.conclude(outcome, counts["handled"], frames.lost - frames.malformed + counts["bad"])


if __name__ == "__main__":
    runtime.main(stage)
