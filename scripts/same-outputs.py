#!/usr/bin/env python3
"""Checks that two run folders (or two `crowdtrack ablation` folders) hold the same outputs: how a
refactor proves it changed no behaviour.

    scripts/same-outputs.py BEFORE AFTER

Every track, detection, link and event file (.csv, .txt) must be byte-identical. JSON reports
must have the same structure and the same names (stages, streams, views), though times may
differ. Printed: one line per difference, then a summary. Exit status 1 on any difference.
"""
import json
import os
import sys

# Files whose content is timing (compared by structure) or a copy of the inputs.
TIMED_JSON = {"latency.json", "trace.json", "run.json", "fuser.json", "results.json", "demo.json"}
SKIP_DIRS = {"logs", "twin", "detector-cache"}


def files_of(root):
    out = set()
    for d, dirs, files in os.walk(root):
        dirs[:] = [x for x in dirs if x not in SKIP_DIRS]
        for f in files:
            out.add(os.path.relpath(os.path.join(d, f), root))
    return out


# Values that differ from run to run by design: the unique service prefix, earlier runs removed.
PER_RUN_KEYS = {"prefix", "dead_runs_removed"}
# Lists whose order is the order things arrived in (trace events): compared as sets.
UNORDERED_KEYS = {"traceEvents"}


def shape(x):
    """The JSON's structure: keys and the string values naming things, numbers left out."""
    if isinstance(x, dict):
        out = {}
        for k, v in x.items():
            if k in PER_RUN_KEYS:
                out[k] = "per-run"
            elif k in UNORDERED_KEYS and isinstance(v, list):
                out[k] = sorted(json.dumps(shape(e), sort_keys=True) for e in v)
            else:
                out[k] = shape(v)
        return out
    if isinstance(x, list):
        return [shape(v) for v in x]
    if isinstance(x, str):
        return x
    return type(x).__name__ if not isinstance(x, (int, float)) or isinstance(x, bool) else "number"


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    a, b = sys.argv[1], sys.argv[2]
    fa, fb = files_of(a), files_of(b)
    problems, same, structural = [], 0, 0
    for f in sorted(fa ^ fb):
        problems.append(f"only in {'BEFORE' if f in fa else 'AFTER'}: {f}")
    for f in sorted(fa & fb):
        pa, pb = os.path.join(a, f), os.path.join(b, f)
        name = os.path.basename(f)
        if name.endswith((".csv", ".txt")):
            if open(pa, "rb").read() != open(pb, "rb").read():
                problems.append(f"differs: {f}")
            else:
                same += 1
        elif name in TIMED_JSON or name.endswith(".json"):
            # Paths inside reports name the run folder: compare them relative to it.
            ta = open(pa).read().replace(os.path.abspath(a), "ROOT")
            tb = open(pb).read().replace(os.path.abspath(b), "ROOT")
            if shape(json.loads(ta)) != shape(json.loads(tb)):
                problems.append(f"structure or names differ: {f}")
            else:
                structural += 1
    for p in problems:
        print(p)
    print(f"{same} files byte-identical, {structural} JSON reports with the same structure and names, "
          f"{len(problems)} difference(s)")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
