#!/usr/bin/env bash
# Whole-process timing of `tnt eval` against TrackEval 1.3.0 and motrics 0.3.0 on the same inputs,
# in the same run: 7 MOT17 train sequences, all frames; one tracker, then ten at once.
# Needs hyperfine (apt-get install hyperfine) and the throw-away venvs of scripts/reference
# (VENV_REF with trackeval, VENV_MOTRICS with motrics==0.3.0).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV_REF=${VENV_REF:-/work/venv-ref}
VENV_MOTRICS=${VENV_MOTRICS:-/work/venv-motrics}
RUNS=${RUNS:-5}
GT=../shared/data/MOT17/train
FX=crates/tnt-mot/tests/data/trackers
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# Plain-text copies (TrackEval cannot read .gz): 5 trackers, each twice under two names = 10.
for t in iou sort bytetrack gt noisy; do
  for k in a b; do
    mkdir -p "$work/trk/$t-$k"
    for f in "$FX/$t"/*.txt.gz; do gunzip -c "$f" > "$work/trk/$t-$k/$(basename "${f%.gz}")"; done
  done
done
cargo build --release -q
TNT=${CARGO_TARGET_DIR:-target}/release/tnt
ten=""; tnt_ten=""
for t in iou sort bytetrack gt noisy; do for k in a b; do ten="$ten $t-$k"; tnt_ten="$tnt_ten --tracker $work/trk/$t-$k"; done; done
PY="scripts/reference/trackeval_cli.py --gt-root $GT --tracker-dir-parent $work/trk --benchmark MOT17"
hyperfine -N -w 1 -r "$RUNS" --export-markdown "$work/one.md" \
  -n "tnt eval (1 tracker)" "$TNT eval --gt $GT --tracker $work/trk/sort-a --format json --out $work/o.json" \
  -n "TrackEval (1 tracker)" "$VENV_REF/bin/python $PY --trackers sort-a" \
  -n "motrics (1 tracker)" "$VENV_MOTRICS/bin/python $PY --impl motrics --trackers sort-a"
hyperfine -N -w 1 -r "$(( RUNS > 3 ? 3 : RUNS ))" --export-markdown "$work/ten.md" \
  -n "tnt eval (10 trackers)" "$TNT eval --gt $GT $tnt_ten --format json --out $work/o.json" \
  -n "TrackEval (10 trackers)" "$VENV_REF/bin/python $PY --trackers $ten" \
  -n "motrics (10 trackers)" "$VENV_MOTRICS/bin/python $PY --impl motrics --trackers $ten"
cat "$work/one.md" "$work/ten.md"
"$TNT" bench eval --gt "$GT" $tnt_ten --repeat 5
