"""What a user would assemble instead of the fuser: ByteTrack (PyPI `trackers`) per view on the
HOG person boxes, feet (bottom centres) onto the ground through each view's Tsai calibration,
per frame a greedy cross-view clustering within GATE metres (one point per view per cluster,
position = mean), global ids carried by the views' local track ids. Writes frame,id,x,y CSV.

usage: multiview_baseline.py SEQ_DIR DETS_DIR OUT.csv [--views View_001,View_002,View_003]
                             [--gate 1.0] [--fps 7]
DETS_DIR/<view>.txt are MOTChallenge detections (frame,-1,x,y,w,h,score,...), person boxes.
SEQ_DIR/<view>/calibration.xml are PETS 2009 Tsai calibrations. --fps is the sequence's frame
rate, given to ByteTrack (its lost-track buffer is counted in frames at that rate).

Provenance: the crowdtrack team's peer (its first version was written for issue 30's baseline
figures), kept here so that `crowdtrack ablation --peer-command` can measure it in the same run;
run through scripts/peer-bytetrack.sh, which installs its pinned packages."""
import argparse, collections, math, os, sys

import numpy as np

if not hasattr(np, "asfarray"):  # trackers 2.6.1 still calls it; numpy 2 removed it
    np.asfarray = lambda a, dtype=float: np.asarray(a, dtype=dtype)
import supervision as sv
import trackers

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import tsai


def read_detections(path):
    """frame -> [[x, y, w, h, score]]; a malformed line stops with its file and line number."""
    dets = collections.defaultdict(list)
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            r = line.strip().split(",")
            try:
                dets[int(r[0])].append([float(x) for x in r[2:7]])
            except (ValueError, IndexError):
                sys.exit(f"{path}:{n}: not a MOTChallenge detection row: {line.strip()!r}")
    return dets


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("seq"), ap.add_argument("dets"), ap.add_argument("out")
    ap.add_argument("--views", default="View_001,View_002,View_003")
    ap.add_argument("--gate", type=float, default=1.0)
    ap.add_argument("--fps", type=float, default=7.0)
    a = ap.parse_args()
    ground = collections.defaultdict(list)  # frame -> [(view, local id, x, y)]
    for v in a.views.split(","):
        cam = tsai.load(os.path.join(a.seq, v, "calibration.xml"))
        dets = read_detections(os.path.join(a.dets, v + ".txt"))
        t = trackers.ByteTrackTracker(frame_rate=a.fps)
        for f in range(1, max(dets) + 1 if dets else 1):
            d = np.array(dets.get(f, []), dtype=float).reshape(-1, 5)
            xyxy = np.c_[d[:, 0], d[:, 1], d[:, 0] + d[:, 2], d[:, 1] + d[:, 3]] if len(d) else np.zeros((0, 4))
            conf = 1 / (1 + np.exp(-d[:, 4])) if len(d) else np.zeros(0)
            o = t.update(sv.Detections(xyxy=xyxy, confidence=conf, class_id=np.zeros(len(d), dtype=int)))
            for (x1, y1, x2, y2), tid in zip(o.xyxy, o.tracker_id if o.tracker_id is not None else []):
                if tid is None or tid < 0:
                    continue
                gx, gy = tsai.i2w(cam, (x1 + x2) / 2, y2)
                ground[f].append((v, int(tid), gx / 1000, gy / 1000))
    gid_of, next_gid, rows = {}, 1, []
    for f in sorted(ground):
        clusters = []  # each: list of points, one per view
        for p in sorted(ground[f], key=lambda p: (p[0], p[1])):
            best, bd = None, a.gate
            for c in clusters:
                if any(q[0] == p[0] for q in c):
                    continue
                dd = math.hypot(p[2] - np.mean([q[2] for q in c]), p[3] - np.mean([q[3] for q in c]))
                if dd < bd:
                    best, bd = c, dd
            best.append(p) if best is not None else clusters.append([p])
        used = set()
        for c in clusters:
            votes = collections.Counter(gid_of[(q[0], q[1])] for q in c if (q[0], q[1]) in gid_of)
            gid = next((g for g, _ in votes.most_common() if g not in used), None)
            if gid is None:
                gid, next_gid = next_gid, next_gid + 1
            used.add(gid)
            for q in c:
                gid_of[(q[0], q[1])] = gid
            rows.append(f"{f},{gid},{np.mean([q[2] for q in c]):.4f},{np.mean([q[3] for q in c]):.4f}")
    with open(a.out, "w") as f:
        f.write("frame,id,x,y\n" + "".join(r + "\n" for r in rows))
    print(f"{len(rows)} rows, {next_gid - 1} global ids -> {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
