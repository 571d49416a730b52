#!/usr/bin/env bash
# How the whole method's cost grows: frames/s of pipelines/multiview.toml (per view a HOG
# detector with the calibration-aware plan and a frame tracker with pixels; ORCA crowd-sim; the
# fuser) on this machine
#   - for 1, 2, 3 and 4 views of the S2.L2 twin (its real motion through the real PETS 2009
#     calibrations View_001 to View_004), and
#   - for crowds of 10, 30 and 60 ORCA-simulated people seen by views 1-3,
# each rendered on the spot (FRAMES frames, seed 1) and scored on the ground plane within 1 m.
# Prints a markdown table (docs/pipeline.md has one); everything else stays under DIR.
#   scripts/scaling.sh [FRAMES] [DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
frames="${1:-100}"
dir="${2:-runs/scaling}"
cal="$(pwd)/data/pets2009/calibration"
gt="$(pwd)/data/pets2009/mot/PETS09-S2L2/gt/gt.txt"
cargo build --release --workspace --locked -q
source scripts/lib/target-dir.sh
bin="$release/crowdtrack"
mkdir -p "$dir"
views() { local n="$1" list=""; for v in $(seq 1 "$n"); do list="$list${list:+,}$cal/View_00$v.xml"; done; echo "$list"; }

run_case() {
    local name="$1"; shift
    echo "scaling: $name" >&2
    rm -rf "${dir:?}/$name"
    "$bin" synth "$@" --frames "$frames" --seed 1 --out "$dir/$name/twin" > "$dir/$name.synth.log" 2>&1
    "$bin" run pipelines/multiview.toml --sequence "$dir/$name/twin/sequence.toml" --out "$dir/$name/run" \
        > "$dir/$name.run.log" 2>&1
    "$bin" eval --gt "$dir/$name/twin/ground_truth.csv" --hyp "$dir/$name/run/tracks.csv" --dist 1 --json \
        > "$dir/$name/eval.json"
}

for n in 1 2 3 4; do
    run_case "views-$n" --from-gt "$gt" --calibrations "$(views "$n")"
done
for c in 10 30 60; do
    run_case "crowd-$c" --crowd "$c" --calibrations "$(views 3)"
done

python3 - "$dir" <<'PY'
import json, statistics, sys
d = sys.argv[1]
cases = [(f"views-{n}", f"S2.L2 twin, {n} view{'s' if n > 1 else ''}") for n in (1, 2, 3, 4)]
cases += [(f"crowd-{c}", f"{c} ORCA people, 3 views") for c in (10, 30, 60)]
print("| sequence | people per frame | frames/s | detector p50 (mean of views) | tracker p50 | fuser p50 | crowd-sim p50 | MOTA | IDF1 |")
print("|---|---|---|---|---|---|---|---|---|")
for name, label in cases:
    lat = json.load(open(f"{d}/{name}/run/latency.json"))
    ev = json.load(open(f"{d}/{name}/eval.json"))
    def p50(prefix):
        xs = [s["work"]["p50_us"] / 1e3 for s in lat["stages"] if s["stage"].startswith(prefix)]
        return statistics.mean(xs) if xs else float("nan")
    people = ev["num_objects"] / max(ev["num_frames"], 1)
    print(f"| {label} | {people:.1f} | {lat['frames_per_s']:.1f} | {p50('detector'):.0f} ms | {p50('tracker'):.1f} ms "
          f"| {p50('fuser'):.1f} ms | {p50('crowd-sim'):.1f} ms | {100 * ev['mota']:.1f}% | {100 * ev['idf1']:.1f}% |")
PY
