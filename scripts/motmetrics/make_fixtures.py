"""Writes the py-motmetrics reference fixtures crowdtrack's evaluator is tested against.

For the two MOTChallenge cases bundled with py-motmetrics (read from the repository's data/motmetrics)
it records what py-motmetrics 1.4.0 computes with IoU distance at 0.5. For constructed
ground-plane cases (seeded, so they regenerate byte for byte) it writes gt.csv / hyp.csv
(`frame,id,x,y` in metres) and what py-motmetrics computes from the Euclidean distance matrix
(gated at max_m) and from the seed paper's radius distance (pairs allowed while d < 2 r).

For the MOTChallenge folder layout it builds, in a temporary folder, GT/<SEQ>/gt/gt.txt for
both cases and RESULTS/<SEQ>.txt (TUD-Stadtmitte's written with single spaces instead of commas,
as many published results are; plus eval-notes.txt, which is not a result, and Extra.txt, a
result without ground truth), and records what py-motmetrics' own eval_motchallenge app computes
there, per sequence and OVERALL (`layout_folder` builds the same folders for the Rust test).

Run through scripts/compare-motmetrics.sh, which creates the virtual environment. With
--check it compares freshly computed values with the committed fixtures instead of writing.
"""

import argparse
import glob
import json
import math
import os
import shutil
import sys
import tempfile
from collections import OrderedDict
from pathlib import Path

import motmetrics as mm
import motmetrics.apps.eval_motchallenge as eval_motchallenge
import numpy as np

METRICS = [
    "num_frames", "num_objects", "num_predictions", "num_unique_objects", "num_matches",
    "num_switches", "num_false_positives", "num_misses", "num_detections",
    "num_fragmentations", "num_transfer", "num_ascend", "num_migrate", "mostly_tracked",
    "partially_tracked", "mostly_lost", "mota", "motp", "precision", "recall", "idtp", "idfp",
    "idfn", "idp", "idr", "idf1",
]


def summary(acc, motp_override=None):
    mh = mm.metrics.create()
    row = mh.compute(acc, metrics=METRICS, name="case").iloc[0]
    out = {}
    for k in METRICS:
        v = float(row[k])
        out[k] = None if math.isnan(v) else (int(v) if k.startswith("num_") or k in ("mostly_tracked", "partially_tracked", "mostly_lost") else v)
    if motp_override is not None:
        out["motp"] = motp_override
    return out


def mot_case(data, name):
    gt = mm.io.loadtxt(str(data / "motmetrics" / name / "gt.txt"), fmt="mot15-2D", min_confidence=1)
    ts = mm.io.loadtxt(str(data / "motmetrics" / name / "test.txt"), fmt="mot15-2D")
    acc = mm.utils.compare_to_groundtruth(gt, ts, "iou", distth=0.5)
    return {"source": f"data/motmetrics/{name}", "measure": {"iou": 0.5}, "metrics": summary(acc)}


def layout_folder(data, root):
    """The MOTChallenge layout of the two cases under root (see the module notes)."""
    for name in ("TUD-Campus", "TUD-Stadtmitte"):
        (root / "gt" / name / "gt").mkdir(parents=True)
        shutil.copy(data / "motmetrics" / name / "gt.txt", root / "gt" / name / "gt" / "gt.txt")
    (root / "results").mkdir()
    shutil.copy(data / "motmetrics/TUD-Campus/test.txt", root / "results" / "TUD-Campus.txt")
    text = (data / "motmetrics/TUD-Stadtmitte/test.txt").read_text()
    (root / "results" / "TUD-Stadtmitte.txt").write_text(text.replace(",", " "))
    (root / "results" / "eval-notes.txt").write_text("not a result\n")
    (root / "results" / "Extra.txt").write_text("1,1,10,10,20,40,1,-1,-1,-1\n")


def folder_case(data):
    """What eval_motchallenge's own steps (its glob, loadtxt, compare_dataframes and
    compute_many with the OVERALL row) give on the layout."""
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        layout_folder(data, root)
        gtfiles = glob.glob(os.path.join(root / "gt", "*/gt/gt.txt"))
        tsfiles = [f for f in glob.glob(os.path.join(root / "results", "*.txt")) if not os.path.basename(f).startswith("eval")]
        gt = OrderedDict([(Path(f).parts[-3], mm.io.loadtxt(f, fmt="mot15-2D", min_confidence=1)) for f in gtfiles])
        ts = OrderedDict([(os.path.splitext(Path(f).parts[-1])[0], mm.io.loadtxt(f, fmt="mot15-2D")) for f in tsfiles])
        accs, names = eval_motchallenge.compare_dataframes(gt, ts)
        table = mm.metrics.create().compute_many(accs, names=names, metrics=METRICS, generate_overall=True)
    out = {}
    for name, row in table.iterrows():
        out[name] = {k: (None if math.isnan(float(row[k])) else (int(row[k]) if k.startswith("num_") or k in ("mostly_tracked", "partially_tracked", "mostly_lost") else float(row[k]))) for k in METRICS}
    return {"source": "data/motmetrics, MOTChallenge layout", "measure": {"iou": 0.5}, "sequences": out}


def walk(rng, people, frames, area, speed):
    """Pedestrians entering at random times and walking straight lines across the area."""
    rows = []
    for pid in range(1, people + 1):
        start = int(rng.integers(1, max(2, frames // 2)))
        length = int(rng.integers(frames // 4, frames))
        p = rng.uniform(0, area, 2)
        heading = rng.uniform(0, 2 * math.pi)
        v = speed * np.array([math.cos(heading), math.sin(heading)])
        for f in range(start, min(frames, start + length) + 1):
            rows.append((f, pid, p[0], p[1]))
            p = p + v + rng.normal(0, 0.02, 2)
    return rows


def hypothesise(rng, gt, noise, miss, fp_rate, area, swap_every, quantum=None):
    """A tracker's output: noisy positions, misses, false positives, identity swaps and
    re-initialised ids after gaps."""
    frames = sorted({r[0] for r in gt})
    by_frame = {f: [r for r in gt if r[0] == f] for f in frames}
    relabel = {}
    next_id = 1000
    last_seen = {}
    rows = []
    for f in frames:
        cur = by_frame[f]
        if swap_every and f % swap_every == 0 and len(cur) >= 2:
            a, b = rng.choice(len(cur), 2, replace=False)
            ia, ib = cur[a][1], cur[b][1]
            relabel[ia], relabel[ib] = relabel.get(ib, ib), relabel.get(ia, ia)
        for (_, pid, x, y) in cur:
            if rng.random() < miss:
                continue
            if pid in last_seen and f - last_seen[pid] > 3:
                relabel[pid] = next_id
                next_id += 1
            last_seen[pid] = f
            hx, hy = x + rng.normal(0, noise), y + rng.normal(0, noise)
            rows.append((f, relabel.get(pid, pid), hx, hy))
        for _ in range(rng.poisson(fp_rate)):
            rows.append((f, int(rng.integers(5000, 5010)), *rng.uniform(0, area, 2)))
    # Tracks that outlive the ground truth add frames only the hypothesis has.
    rows.append((frames[-1] + 2, 9999, 1.0, 1.0))
    out = []
    seen = set()
    for f, i, x, y in rows:
        if (f, i) in seen:
            continue
        seen.add((f, i))
        if quantum:
            x, y = round(x / quantum) * quantum, round(y / quantum) * quantum
        out.append((f, i, round(float(x), 4), round(float(y), 4)))
    return out


def write_csv(path, rows):
    with open(path, "w") as fh:
        fh.write("frame,id,x,y\n")
        for f, i, x, y in sorted(rows, key=lambda r: (r[0], r[1])):
            fh.write(f"{f},{i},{x!r},{y!r}\n")


def read_csv(path):
    rows = []
    with open(path) as fh:
        next(fh)
        for line in fh:
            f, i, x, y = line.strip().split(",")
            rows.append((int(f), int(i), float(x), float(y)))
    return rows


def ground_acc(gt, hyp, gate):
    """Accumulates frame by frame over every frame either table has; `gate(d)` keeps a pair."""
    frames = sorted({r[0] for r in gt} | {r[0] for r in hyp})
    acc = mm.MOTAccumulator(auto_id=False)
    for f in frames:
        g = [r for r in gt if r[0] == f]
        h = [r for r in hyp if r[0] == f]
        d = np.full((len(g), len(h)), np.nan)
        for a, ra in enumerate(g):
            for b, rb in enumerate(h):
                d2 = (ra[2] - rb[2]) ** 2 + (ra[3] - rb[3]) ** 2
                d[a, b] = gate(d2)
        acc.update([r[1] for r in g], [r[1] for r in h], d, frameid=f)
    return acc


CASES = {
    # name: (seed, people, frames, area m, speed m/frame, noise m, miss, fp/frame, swap_every, quantum)
    "sparse-walk": (1, 12, 120, 20.0, 0.18, 0.15, 0.05, 0.3, 37, None),
    "dense-walk": (2, 40, 100, 12.0, 0.2, 0.3, 0.1, 1.0, 11, None),
    "grid-ties": (3, 16, 60, 8.0, 0.25, 0.25, 0.1, 0.5, 13, 0.5),
}


def ground_case(out_dir, name, params, write):
    seed, people, frames, area, speed, noise, miss, fp, swap_every, quantum = params
    case_dir = out_dir / name
    if write:
        rng = np.random.default_rng(seed)
        gt = walk(rng, people, frames, area, speed)
        if quantum:
            gt = [(f, i, round(round(x / quantum) * quantum, 4), round(round(y / quantum) * quantum, 4)) for f, i, x, y in gt]
        else:
            gt = [(f, i, round(float(x), 4), round(float(y), 4)) for f, i, x, y in gt]
        hyp = hypothesise(rng, gt, noise, miss, fp, area, swap_every, quantum)
        case_dir.mkdir(parents=True, exist_ok=True)
        write_csv(case_dir / "gt.csv", gt)
        write_csv(case_dir / "hyp.csv", hyp)
    # Always compute from the files as written, so Rust reads exactly the same numbers.
    gt, hyp = read_csv(case_dir / "gt.csv"), read_csv(case_dir / "hyp.csv")
    results = []
    for max_m in (0.5, 1.0):
        acc = ground_acc(gt, hyp, lambda d2, m=max_m: math.sqrt(d2) if d2 <= m * m else np.nan)
        results.append({"measure": {"euclidean": max_m}, "metrics": summary(acc)})
    radius = 0.5
    acc = ground_acc(gt, hyp, lambda d2: math.sqrt(d2) if math.sqrt(d2) < 2 * radius else np.nan)
    ev = acc.mot_events
    d = ev[ev.Type.isin(["MATCH", "SWITCH"])].D.to_numpy()
    motp = float(1.0 - np.mean(np.maximum(0.0, d / radius - 1.0)))
    results.append({"measure": {"paper_radius": radius}, "metrics": summary(acc, motp)})
    return {"source": f"constructed, seed {seed}", "gt": "gt.csv", "hyp": "hyp.csv", "evaluations": results}


def close(a, b):
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= 1e-9 * max(1.0, abs(a))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, required=True, help="the repository's data/ folder")
    ap.add_argument("--out", type=Path, required=True, help="fixture folder (tests/fixtures/motmetrics)")
    ap.add_argument("--check", action="store_true", help="compare with committed fixtures instead of writing")
    args = ap.parse_args()
    expected = {
        "version": mm.__version__,
        "mot": {name: mot_case(args.data, name) for name in ("TUD-Campus", "TUD-Stadtmitte")},
        "ground": {name: ground_case(args.out, name, p, write=not args.check) for name, p in CASES.items()},
        "folder": folder_case(args.data),
    }
    path = args.out / "expected.json"
    if args.check:
        old = json.loads(path.read_text())
        bad = []
        for kind in ("mot", "ground"):
            for name, case in expected[kind].items():
                evs_new = case.get("evaluations", [case])
                evs_old = old[kind][name].get("evaluations", [old[kind][name]])
                for en, eo in zip(evs_new, evs_old):
                    for k, v in en["metrics"].items():
                        if not close(v, eo["metrics"][k]):
                            bad.append(f"{kind}/{name} {en['measure']} {k}: fixture {eo['metrics'][k]} now {v}")
        old_folder = old.get("folder", {}).get("sequences", {})
        for name, metrics in expected["folder"]["sequences"].items():
            for k, v in metrics.items():
                if name not in old_folder or not close(v, old_folder[name][k]):
                    bad.append(f"folder/{name} {k}: fixture {old_folder.get(name, {}).get(k)} now {v}")
        print("\n".join(bad) if bad else f"fixtures agree with py-motmetrics {mm.__version__}")
        sys.exit(1 if bad else 0)
    args.out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(expected, indent=1, sort_keys=True) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
