# Sourced by the detector scripts: the repository root as the working directory, the real S2.L1
# View_001 frames (`$frames`, fetched and cached on first use), the repository's PETS 2009 data
# (`$data`), a release build of the detector, and a temporary folder (`$tmp`) removed on exit.
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
source "$root/scripts/lib/target-dir.sh"
manifest="$(scripts/get-pets2009-s2l1.sh | tail -n 1)"
frames="$(dirname "$manifest")/View_001/img"
data="$root/data/pets2009"
cargo build --release -q -p detector
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
