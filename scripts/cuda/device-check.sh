#!/usr/bin/env bash
# The GPU check, for a machine with an NVIDIA GPU and driver, in one short run: TrackletNet on
# `--device cuda` against `--device cpu` in the same run (scoring throughput, tracking output,
# training steps), on the demo scene, and on MOT17 when ../shared/data is there.
# Usage: [CUDA_PATH=DIR] scripts/cuda/device-check.sh [TNT_BINARY built with --features cuda] [OUT_DIR]
# A binary built on another machine may come as `xz -T0 -6` of it (it is unpacked into OUT_DIR).
# Kernels that call exp, log or tanh need libdevice.10.bc under $CUDA_PATH/nvvm/libdevice (a CUDA
# toolkit has it; without one, scripts/cuda/libdevice-from-pypi.sh DIR fetches it).
set -uo pipefail
BIN="${1:-target/release/tnt}"
OUT="${2:-${OUT:-$(mktemp -d)}}"
mkdir -p "$OUT"
case "$BIN" in *.xz) xz -dc "$BIN" >"$OUT/tnt" && chmod +x "$OUT/tnt" && BIN="$OUT/tnt" ;; esac
step() { echo; echo "== $*"; }
timed() { local t0 rc; t0=$(date +%s%N); "$@"; rc=$?; echo "($(( ($(date +%s%N) - t0) / 1000000 )) ms, rc $rc)"; return $rc; }
step "GPU"
nvidia-smi -L || echo "nvidia-smi: not found"
found=""
for r in "${CUDA_PATH:-}" /usr/local/cuda /opt/cuda /usr/lib/cuda /usr; do
  if [ -n "$r" ] && [ -f "$r/nvvm/libdevice/libdevice.10.bc" ]; then found="$r/nvvm/libdevice/libdevice.10.bc"; break; fi
done
echo "libdevice: ${found:-not found (set CUDA_PATH; see scripts/cuda/libdevice-from-pypi.sh)}"
"$BIN" --version
step "TrackletNet scoring, cuda then cpu"
timed "$BIN" --device cuda bench trackletnet --rows 0,16 --passes 3
timed "$BIN" --device cpu bench trackletnet --rows 0,16 --passes 3
step "demo scene with the TrackletNet cost, cpu then cuda: the output files should be the same"
"$BIN" demo --out "$OUT/demo" --set cost=trackletnet | tail -4
for d in cpu cuda; do
  timed "$BIN" --device $d track "$OUT/demo/data" --out "$OUT/demo-$d" --set cost=trackletnet | tail -2
done
cmp "$OUT/demo-cpu/SYNTH-01.txt" "$OUT/demo-cuda/SYNTH-01.txt" && echo "demo: identical files"
"$BIN" eval --gt "$OUT/demo/data" --tracker "$OUT/demo-cpu" --tracker "$OUT/demo-cuda" | tail -4
step "training 200 steps of the fast TrackletNet on the demo scene, cuda then cpu"
for d in cuda cpu; do
  timed "$BIN" --device $d train "$OUT/demo/data" --arch fast --steps 200 --seed 0 --out "$OUT/fast-$d.safetensors" 2>&1 | tail -3
done
if [ -d ../shared/data/MOT17/train ]; then
  step "MOT17 second halves with the TrackletNet cost, cpu then cuda"
  for d in cpu cuda; do
    timed "$BIN" --device $d track ../shared/data/MOT17/train --frames second-half --out "$OUT/mot17-$d" --set cost=trackletnet | tail -2
  done
  "$BIN" eval --gt ../shared/data/MOT17/train --frames second-half --tracker "$OUT/mot17-cpu" --tracker "$OUT/mot17-cuda" | tail -4
  step "the paper configuration, 100 training steps on cuda"
  timed "$BIN" --device cuda train ../shared/data/MOT17/train --arch paper --steps 100 --seed 0 --out "$OUT/paper-cuda.safetensors" 2>&1 | tail -3
fi
echo; echo "outputs in $OUT"
