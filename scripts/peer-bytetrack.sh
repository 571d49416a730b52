#!/usr/bin/env bash
# The per-view ByteTrack assembly a user would build instead of the fuser (scripts/peers/), with
# its pinned packages in a virtual environment cached outside the repository. Made to be
# crowdtrack ablation's --peer-command:
#   crowdtrack ablation --frame-steps 3 --peer-command 'scripts/peer-bytetrack.sh {twin} {detections} {out} --fps {fps}'
#   scripts/peer-bytetrack.sh TWIN DETS_DIR OUT.csv [--views V1,V2] [--gate 1.0] [--fps 7]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/lib/venv.sh"
python="$(pinned_venv venv-peer "trackers==2.6.1" "supervision==0.34.1" "numpy==2.2.6" "scipy==1.17.1" "opencv-python==5.1.0.95")"
exec "$python" "$here/peers/multiview_baseline.py" "$@"
