#!/usr/bin/env bash
# The test suite, as CI runs it: the Debian packages the build needs (fonts for pictures), the
# real PETS 2009 S2.L1 frames (cached), the committed py-motmetrics fixtures checked against
# py-motmetrics itself, the Python stages' environment (iceoryx2, OpenCV; cached), every Rust
# test, then one run over two hosts in network namespaces where the machine allows them.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
scripts/lib/system-packages.sh
scripts/get-pets2009-s2l1.sh >/dev/null
scripts/compare-motmetrics.sh --check
scripts/python-stages-env.sh >/dev/null
cargo test --workspace --locked "$@"
# A run over two hosts (network namespaces on this machine) with the binaries the tests built;
# exit 77 means the machine does not allow network namespaces, which the script says.
two_hosts=0
source scripts/lib/target-dir.sh
bin_dir="$(cargo_target_dir)/debug"
case " $* " in *" --release "*) bin_dir="$release" ;; esac
scripts/two-hosts.sh --bin-dir "$bin_dir" --frames 30 --out "${TMPDIR:-/tmp}/crowdtrack-two-hosts-$$" || two_hosts=$?
case "$two_hosts" in
  0) ;;
  77) echo "test: the two-host run (scripts/two-hosts.sh) was not run on this machine" >&2 ;;
  *) exit "$two_hosts" ;;
esac
