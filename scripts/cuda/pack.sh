#!/usr/bin/env bash
# Builds tnt with CUDA and packs it for a GPU machine that cannot build it (no network): out/cuda/tnt.xz
# (the stripped binary, about 25 MB) and out/cuda/cudaroot (libdevice, for CUDA_PATH). There:
#   CUDA_PATH=out/cuda/cudaroot scripts/cuda/device-check.sh out/cuda/tnt.xz
# (out/ is git-ignored: copy out/cuda along with the checkout, e.g. as a carried path).
# Where GitHub is out of reach, run scripts/cuda/tracel-llvm-from-debian.sh once first.
set -euo pipefail
cd "$(dirname "$0")/../.."
TARGET="${CARGO_TARGET_DIR:-target}"
cargo build --release --locked -p tnt-cli --features cuda
mkdir -p out/cuda
strip -o out/cuda/tnt "$TARGET/release/tnt"
xz -T0 -6 -f out/cuda/tnt
[ -f out/cuda/cudaroot/nvvm/libdevice/libdevice.10.bc ] || scripts/cuda/libdevice-from-pypi.sh out/cuda/cudaroot
ls -la out/cuda/tnt.xz out/cuda/cudaroot/nvvm/libdevice/libdevice.10.bc
