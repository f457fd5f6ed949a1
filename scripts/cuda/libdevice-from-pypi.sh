#!/usr/bin/env bash
# Fetches libdevice.10.bc, NVIDIA's math library in LLVM bitcode, from the nvidia-cuda-nvcc-cu12
# wheel on PyPI into DIR/nvvm/libdevice/, for machines with an NVIDIA driver but no CUDA toolkit.
# burn's CUDA backend links it into kernels that call exp, log, tanh and the like; it looks for it
# under $CUDA_PATH (then /usr/local/cuda, /opt/cuda, /usr/lib/cuda, /usr).
# Usage: scripts/cuda/libdevice-from-pypi.sh DIR    then: export CUDA_PATH=DIR
set -euo pipefail
DIR="${1:?usage: $0 DIR}"
VERSION="${NVCC_WHEEL_VERSION:-12.9.86}"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
python3 -m venv "$WORK/venv"
"$WORK/venv/bin/pip" download -q "nvidia-cuda-nvcc-cu12==$VERSION" --no-deps -d "$WORK/wheel"
mkdir -p "$DIR/nvvm/libdevice"
python3 - "$WORK/wheel" "$DIR/nvvm/libdevice/libdevice.10.bc" <<'PY'
import os, sys, zipfile
wheel_dir, dest = sys.argv[1], sys.argv[2]
(name,) = os.listdir(wheel_dir)
with zipfile.ZipFile(os.path.join(wheel_dir, name)) as z:
    data = z.read("nvidia/cuda_nvcc/nvvm/libdevice/libdevice.10.bc")
tmp = dest + ".tmp"
with open(tmp, "wb") as f:
    f.write(data)
os.replace(tmp, dest)
print(f"{dest}: {len(data)} bytes, from {name}")
PY
echo "export CUDA_PATH=$(cd "$DIR" && pwd)"
