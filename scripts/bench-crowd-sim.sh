#!/usr/bin/env bash
# crowd-sim's ORCA step against RVO2's own (pyrvo do_step), same Circle scenario, same run.
#   scripts/bench-crowd-sim.sh [STEPS]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
steps="${1:-100}"
cd "$root"
source "$root/scripts/lib/target-dir.sh"
cargo build --release -q -p crowd-sim
printf '%-7s %14s %14s %14s %10s\n' agents "RVO2 ms/step" "ours 1 thread" "ours 2 threads" "speed-up"
for n in 250 1000 5000; do
    rvo=$(scripts/rvo2-python.sh scripts/rvo2/bench_rvo2.py --agents "$n" --steps "$steps" | python3 -c 'import json,sys; print(json.load(sys.stdin)["ms_per_step"])')
    one=$("$release"/crowd-sim bench --agents "$n" --steps "$steps" --threads 1 --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["ms_per_step"])')
    two=$("$release"/crowd-sim bench --agents "$n" --steps "$steps" --threads 2 --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["ms_per_step"])')
    python3 -c "print(f'{$n:<7d} {$rvo:14.3f} {$one:14.3f} {$two:14.3f} {$rvo/$one:9.1f}x')"
done
