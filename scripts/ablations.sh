#!/usr/bin/env bash
# Regenerates the `tnt` rows of the results table of docs/results.md: each variant tracked and scored on
# one split of a benchmark root, printed as a table (HOTA / IDF1 / MOTA x100, IDSW).
#
#   cargo build --release -p tnt-cli
#   scripts/ablations.sh [first-half|second-half|all|A..B] [benchmark root]
#
# Defaults: second-half, ../shared/data/MOT17/train. TNT=path/to/tnt picks the binary (default
# target/release/tnt, or $CARGO_TARGET_DIR/release/tnt). Needs only the binary and awk.
set -euo pipefail
cd "$(dirname "$0")/.."
split=${1:-second-half}
root=${2:-../shared/data/MOT17/train}
tnt=${TNT:-${CARGO_TARGET_DIR:-target}/release/tnt}
[ -x "$tnt" ] || { echo "ablations.sh: no tnt binary at $tnt (cargo build --release -p tnt-cli, or set TNT)" >&2; exit 1; }
[ -d "$root" ] || { echo "ablations.sh: no benchmark root at $root" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# name|settings (space-separated key=value for --set, or --flag=value passed as it is)
rows=(
  "linear cost (default)|"
  "mot17 preset|--preset=mot17"
  "mot17 preset, no hold|--preset=mot17 hold=0"
  "linear, hold 15|hold=15"
  "linear, no reuniting|reunite_gap=0"
  "linear, no end extension|extend=0"
  "linear, no border completion|border_window=0"
  "linear, none of these three|reunite_gap=0 extend=0 border_window=0"
  "linear, ego_motion off|ego_motion=false"
  "linear, five-move search|linking=\"search\""
  "linear, search from the links|linking=\"links-search\""
  "linear, search with assign only|linking=\"search\" moves=\"assign\""
  "linear, no interpolation|interpolate=false"
  "linear, no smoothing|smooth=0"
  "tracklets alone|linking=\"none\""
  "motion cost|cost=\"motion\""
  "motion, ego_motion off|cost=\"motion\" ego_motion=false"
  "motion, five-move search|cost=\"motion\" linking=\"search\""
  "motion, no interpolation|cost=\"motion\" interpolate=false"
  "TrackletNet fast (built in)|cost=\"trackletnet\""
  "TrackletNet, ego_motion off|cost=\"trackletnet\" ego_motion=false"
  "TrackletNet, five-move search|cost=\"trackletnet\" linking=\"search\""
)

printf '%s on %s (%s)\n' "$("$tnt" --version)" "$root" "$split"
printf '%-36s %7s %7s %7s %6s\n' variant HOTA IDF1 MOTA IDSW
for r in "${rows[@]}"; do
  name=${r%%|*}
  args=()
  for s in ${r#*|}; do
    if [[ $s == --* ]]; then args+=("$s"); else args+=(--set "$s"); fi
  done
  rm -rf "$work/out"
  if ! "$tnt" track "$root" --out "$work/out" --frames "$split" "${args[@]}" >/dev/null 2>"$work/log"; then
    echo "ablations.sh: tracking failed for \"$name\":" >&2
    cat "$work/log" >&2
    exit 1
  fi
  "$tnt" eval --gt "$root" --tracker "$work/out" --frames "$split" --format csv --out "$work/e.csv" >/dev/null 2>"$work/log" || {
    cat "$work/log" >&2
    exit 1
  }
  awk -v name="$name" -f scripts/combined_table.awk "$work/e.csv"
done
