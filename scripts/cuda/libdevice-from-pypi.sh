#!/usr/bin/env bash
# Fetches libdevice.10.bc, NVIDIA's math library in LLVM bitcode, from the nvidia-cuda-nvcc-cu12
# wheel on PyPI into DIR/nvvm/libdevice/, for machines with an NVIDIA driver but no CUDA toolkit.
# burn's CUDA backend links it into kernels that call exp, log, tanh and the like; it looks for it
# under $CUDA_PATH (then /usr/local/cuda, /opt/cuda, /usr/lib/cuda, /usr). The wheel's ptxas (NVIDIA's
# PTX assembler, a CPU program, 35 MB) comes along into DIR/bin with WITH_PTXAS=1: the offline PTX
# check (docs/gpu.md) assembles the PTX that tnt's CUDA build generates with it, without a GPU.
# Usage: [WITH_PTXAS=1] scripts/cuda/libdevice-from-pypi.sh DIR    then: export CUDA_PATH=DIR
set -euo pipefail
DIR="${1:?usage: $0 DIR}"
VERSION="${NVCC_WHEEL_VERSION:-12.9.86}"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
python3 -m venv "$WORK/venv"
"$WORK/venv/bin/pip" download -q "nvidia-cuda-nvcc-cu12==$VERSION" --no-deps -d "$WORK/wheel"
python3 - "$WORK/wheel" "$DIR" "${WITH_PTXAS:-0}" <<'PY'
import os, sys, zipfile
wheel_dir, root, with_ptxas = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
(name,) = os.listdir(wheel_dir)
members = [("nvidia/cuda_nvcc/nvvm/libdevice/libdevice.10.bc", "nvvm/libdevice/libdevice.10.bc", 0o644)]
if with_ptxas:
    members.append(("nvidia/cuda_nvcc/bin/ptxas", "bin/ptxas", 0o755))
with zipfile.ZipFile(os.path.join(wheel_dir, name)) as z:
    for member, dest, mode in members:
        data = z.read(member)
        dest = os.path.join(root, dest)
        os.makedirs(os.path.dirname(dest), exist_ok=True)
        tmp = dest + ".tmp"
        with open(tmp, "wb") as f:
            f.write(data)
        os.chmod(tmp, mode)
        os.replace(tmp, dest)
        print(f"{dest}: {len(data)} bytes, from {name}")
PY
echo "export CUDA_PATH=$(cd "$DIR" && pwd)"
