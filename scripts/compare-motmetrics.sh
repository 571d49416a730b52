#!/usr/bin/env bash
# Regenerates (default) or checks (--check) the py-motmetrics fixtures in
# shared/tests/fixtures/motmetrics, in a virtual environment kept in the crowdtrack cache.
#   scripts/compare-motmetrics.sh           # write fixtures
#   scripts/compare-motmetrics.sh --check   # compare py-motmetrics with the committed ones
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cache="${CROWDTRACK_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/crowdtrack}"
data="${CROWDTRACK_DATA:-$root/data}"
venv="$cache/venv-motmetrics"
if ! "$venv/bin/python" -c 'import motmetrics' 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet motmetrics==1.4.0 numpy==1.26.4 scipy==1.17.1 pandas==3.0.6
fi
exec "$venv/bin/python" "$root/scripts/motmetrics/make_fixtures.py" --data "$data" --out "$root/shared/tests/fixtures/motmetrics" "$@"
