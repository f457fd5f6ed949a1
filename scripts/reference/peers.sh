#!/usr/bin/env bash
# `tnt` beside its motion-only peers on one MOT17 split, in one table (HOTA / IDF1 / MOTA x100, IDSW).
# The peers are installed from PyPI into throw-away virtualenvs (never dependencies of tnt) and
# restarted at the split's first frame, as the protocol of ../shared/data/README.md asks.
#
#   cargo build --release -p tnt-cli
#   scripts/reference/peers.sh [first-half|second-half|all]        (default second-half)
#
# Peers: SORT (`sort-track` 0.0.8), ByteTrack (`cjm-byte-track` 0.0.6) and roboflow's `trackers`
# 2.6.1 (SORT, ByteTrack, OC-SORT, BoT-SORT). BOXMOT=1 adds boxmot 25.0.0's BoT-SORT (no re-ID, no
# camera-motion compensation: MOT17 here has no frames); its venv pulls torch, about 6 GB.
# VENV_DIR (default /tmp/tnt-peers) holds the venvs and outputs; TNT picks the tnt binary.
set -euo pipefail
cd "$(dirname "$0")/../.."
split=${1:-second-half}
root=../shared/data/MOT17/train
tnt=${TNT:-${CARGO_TARGET_DIR:-target}/release/tnt}
dir=${VENV_DIR:-/tmp/tnt-peers}
[ -x "$tnt" ] || { echo "peers.sh: no tnt binary at $tnt (cargo build --release -p tnt-cli, or set TNT)" >&2; exit 1; }
[ -d "$root" ] || { echo "peers.sh: no MOT17 train root at $root" >&2; exit 1; }
mkdir -p "$dir"
out="$dir/out-$split"
rm -rf "$out"
mkdir -p "$out"

py="$dir/venv/bin/python"
if ! "$py" -c "import trackers, sort, cjm_byte_track" 2>/dev/null; then
  echo "peers.sh: installing the peers into $dir/venv" >&2
  python3 -m venv "$dir/venv"
  "$dir/venv/bin/pip" install -q trackers==2.6.1 cjm-byte-track==0.0.6 filterpy lap
  "$dir/venv/bin/pip" install -q --no-deps sort-track==0.0.8
fi
"$py" scripts/reference/peers_half.py --half "$split" --out "$out"
"$py" scripts/reference/peers_trackers.py --half "$split" --out "$out"
names=(sort bytetrack rf-sort rf-bytetrack rf-ocsort rf-botsort)

if [ "${BOXMOT:-0}" = 1 ]; then
  bpy="$dir/venv-boxmot/bin/python"
  if ! "$bpy" -c "import boxmot" 2>/dev/null; then
    echo "peers.sh: installing boxmot into $dir/venv-boxmot (pulls torch, about 6 GB)" >&2
    python3 -m venv "$dir/venv-boxmot"
    "$dir/venv-boxmot/bin/pip" install -q boxmot==25.0.0
  fi
  # Each sequence's frame range for the split, from _common.split_frames (as the other peers use).
  "$py" - "$root" "$split" > "$out/ranges" <<'PY'
import os, sys
sys.path.insert(0, "scripts/reference")
from _common import read_seqinfo, split_frames
root, split = sys.argv[1], sys.argv[2]
for s in sorted(os.listdir(root)):
    d = os.path.join(root, s)
    if os.path.isfile(os.path.join(d, "seqinfo.ini")):
        print(d, *split_frames(int(read_seqinfo(d)["seqLength"]), split))
PY
  while read -r seq first last; do
    "$bpy" scripts/reference/botsort_cmc.py "$seq" det/det.txt "$first" "$last" "$out/boxmot-botsort" \
      --cmc none --no-images >/dev/null 2>&1
  done < "$out/ranges"
  names+=(boxmot-botsort)
fi

"$tnt" track "$root" --out "$out/tnt" --frames "$split" >/dev/null 2>&1
"$tnt" track "$root" --out "$out/tnt-mot17-preset" --frames "$split" --preset mot17 >/dev/null 2>&1
args=(--tracker "$out/tnt" --tracker "$out/tnt-mot17-preset")
for n in "${names[@]}"; do args+=(--tracker "$out/$n"); done
"$tnt" eval --gt "$root" "${args[@]}" --frames "$split" --format csv --out "$out/eval.csv" >/dev/null
printf 'MOT17 %s, public FRCNN detections, no images\n' "$split"
printf '%-36s %7s %7s %7s %6s\n' tracker HOTA IDF1 MOTA IDSW
awk -f scripts/combined_table.awk "$out/eval.csv"
