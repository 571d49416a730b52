#!/usr/bin/env bash
# One run over two hosts on this machine: two network namespaces joined by a veth pair (addresses
# 10.77.0.1 and 10.77.0.2 exist only inside them), a launcher in each with its share of
# pipelines/multiview-two-hosts.toml (host `cams`: views 1-2, detector + tracker; host `fusion`:
# view 3, crowd-sim and the fuser), their bridges talking Zenoh over TCP across the pair. Renders
# the 3-view S2.L2 twin, runs the same pipeline and seed on one host for comparison, and checks:
# both hosts complete with nothing dropped, the fusion host's tracks equal the one-host run's
# byte for byte, and each bridge's clock offset holds the true one (0: the namespaces share a
# clock) within its stated uncertainty. Prints the latency each crossing stream gained (p50/p99
# of its edge, two hosts against one) and the bytes per frame that crossed. Removes the
# namespaces on exit. Exit 0: all checks passed; 1: a check failed; 77: this machine does not
# allow network namespaces (needs root or CAP_NET_ADMIN, and iproute2).
#
#   scripts/two-hosts.sh [--frames N] [--bin-dir DIR] [--out DIR]
#   (default: 60 frames, cargo's release folder, runs/two-hosts; build first with
#    cargo build --release --workspace)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
frames=60
source "$root/scripts/lib/target-dir.sh"
bin_dir="$release"
out="$root/runs/two-hosts"
while [ $# -gt 0 ]; do
  case "$1" in
    --frames) frames="$2"; shift 2 ;;
    --bin-dir) bin_dir="$(cd "$2" && pwd)"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "two-hosts: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
say() { echo "two-hosts: $*" >&2; }
ct="$bin_dir/crowdtrack"
[ -x "$ct" ] || { say "no $ct: build first (cargo build --release --workspace) or pass --bin-dir"; exit 2; }
command -v ip >/dev/null 2>&1 || { say "skipped: no \`ip\` (iproute2) on this machine"; exit 77; }

ns_a="ct2h-cams-$$"
ns_b="ct2h-fusion-$$"
veth_a="ct$$a"
veth_b="ct$$b"
cleanup() {
  ip netns del "$ns_a" 2>/dev/null || true
  ip netns del "$ns_b" 2>/dev/null || true
}
trap cleanup EXIT
if ! why="$(ip netns add "$ns_a" 2>&1)"; then
  say "skipped: this machine does not allow network namespaces (ip netns add: $why)"
  exit 77
fi
if ! why="$( {
  ip netns add "$ns_b" &&
    ip link add "$veth_a" netns "$ns_a" type veth peer name "$veth_b" netns "$ns_b" &&
    ip -n "$ns_a" addr add 10.77.0.1/24 dev "$veth_a" &&
    ip -n "$ns_b" addr add 10.77.0.2/24 dev "$veth_b" &&
    ip -n "$ns_a" link set lo up && ip -n "$ns_b" link set lo up &&
    ip -n "$ns_a" link set "$veth_a" up && ip -n "$ns_b" link set "$veth_b" up
} 2>&1)"; then
  say "skipped: this machine does not allow the namespaces' virtual network (ip: $why)"
  exit 77
fi
command -v python3 >/dev/null 2>&1 || { say "skipped: the checks need python3"; exit 77; }

rm -rf "$out"
mkdir -p "$out"
pipeline="$root/pipelines/multiview-two-hosts.toml"
say "rendering $frames frames of the S2.L2 twin (views 1-3, seed 1)"
"$ct" synth --s2l2-twin --frames "$frames" --seed 1 --out "$out/twin" --json >/dev/null
sequence="$out/twin/sequence.toml"

say "one host: every stage here"
"$ct" run "$pipeline" --sequence "$sequence" --out "$out/one-host" --json >"$out/one-host.json" 2>"$out/one-host.err" ||
  { tail -n 5 "$out/one-host.err" >&2; say "FAILED: the one-host run"; exit 1; }

session="two-hosts-$$"
say "two hosts: cams (10.77.0.1, views 1-2) and fusion (10.77.0.2, view 3, crowd-sim, fuser), session $session"
ip netns exec "$ns_a" "$ct" run "$pipeline" --sequence "$sequence" --out "$out/cams" --host cams --session "$session" \
  --json >"$out/cams.json" 2>"$out/cams.err" &
cams_pid=$!
status_b=0
ip netns exec "$ns_b" "$ct" run "$pipeline" --sequence "$sequence" --out "$out/fusion" --host fusion --session "$session" \
  --json >"$out/fusion.json" 2>"$out/fusion.err" || status_b=$?
status_a=0
wait "$cams_pid" || status_a=$?

python3 - "$out" "$frames" "$status_a" "$status_b" <<'EOF'
import json, sys
out, frames, status_a, status_b = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
failed = []
def check(ok, what):
    print(("ok      " if ok else "FAILED  ") + what)
    if not ok:
        failed.append(what)
def tail(name):
    try:
        return "".join(open(f"{out}/{name}.err").readlines()[-4:])
    except OSError:
        return ""
check(status_a == 0, f"host cams completed (exit {status_a}) {tail('cams') if status_a else ''}")
check(status_b == 0, f"host fusion completed (exit {status_b}) {tail('fusion') if status_b else ''}")
if failed:
    sys.exit(1)
load = lambda p: json.load(open(p))
one, cams, fusion = (load(f"{out}/{d}/latency.json") for d in ("one-host", "cams", "fusion"))
a = open(f"{out}/one-host/tracks.csv").read().splitlines()
b = open(f"{out}/fusion/tracks.csv").read().splitlines()
same = sum(x == y for x, y in zip(a, b))
check(a == b and len(a) > 1, f"fusion host's tracks equal the one-host run's ({len(b)} rows, {same} identical, one host {len(a)})")
for name, lat in (("one host", one), ("cams", cams), ("fusion", fusion)):
    dropped = sum(s["dropped"] for s in lat["stages"])
    check(dropped == 0, f"{name}: 0 inputs dropped (got {dropped})")
crossed = 0
for host, other in (("cams", "fusion"), ("fusion", "cams")):
    r = load(f"{out}/{host}/bridge-{host}.json")
    c = r["clocks"][other]
    check(abs(c["offset_ns"]) <= c["uncertainty_ns"],
          f"{host}'s estimate of {other}'s clock: {c['offset_ns'] / 1e3:+.1f} us within {c['uncertainty_ns'] / 1e3:.1f} us of the true 0")
    lost = sum(t["lost"] for t in r["received"])
    check(lost == 0, f"{host}: nothing lost between the bridges (lost {lost})")
    crossed += sum(t["bytes"] for t in r["sent"])
print(f"\n{crossed / frames / 1024:.1f} KiB per frame crossed between the hosts "
      f"({crossed} bytes of payload and headers in {frames} frames, both ways; Zenoh's framing not counted)")
print("\nlatency of each stream that crosses (ms: p50 / p99 of its edge, producer's send to reader's receive)")
print(f"{'edge':42s} {'one host':>16s} {'two hosts':>16s} {'added p50':>10s}")
edges_one = {(e["stream"], e["to"]): e["latency"] for e in one["edges"]}
for lat in (fusion, cams):
    for e in lat["edges"]:
        key = (e["stream"], e["to"])
        stream = e["stream"].split("[")[0]
        crosses = (lat is fusion and stream in ("particles", "appearance") and "View_003" not in e["stream"]) or \
                  (lat is cams and stream == "feedback")
        if not crosses or e["to"] == "bridge" or key not in edges_one:
            continue
        o, t = edges_one[key], e["latency"]
        print(f"{e['stream'] + ' -> ' + e['to']:42s} {o['p50_us'] / 1e3:7.2f} / {o['p99_us'] / 1e3:6.2f} "
              f"{t['p50_us'] / 1e3:7.2f} / {t['p99_us'] / 1e3:6.2f} {(t['p50_us'] - o['p50_us']) / 1e3:+9.2f}")
print(f"\nframes/s: one host {one['frames_per_s']:.1f}; two hosts: cams {cams['frames_per_s']:.1f}, fusion {fusion['frames_per_s']:.1f}")
sys.exit(1 if failed else 0)
EOF
