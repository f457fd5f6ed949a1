#!/usr/bin/env python3
"""Test oracle for tnt-reid: the DeepSORT Market-1501 re-ID forward pass in NumPy (float64), written
from the architecture, reading the checkpoint's raw (unfolded) tensors, so batch-norm folding, the
convolutions, pooling and normalisation of the Rust network are all checked independently.

usage: reid_numpy.py RAW.safetensors CROPS.f32 N OUT.f32
  RAW.safetensors  every checkpoint tensor, unfolded (conv.0.weight, conv.1.running_mean, ...)
  CROPS.f32        N x 3 x 128 x 64 little-endian float32, already ImageNet-normalised
  OUT.f32          written: N x 512 float32 L2-normalised embeddings
"""
import json
import struct
import sys

import numpy as np


def load_safetensors(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8 : 8 + n])
    body = data[8 + n :]
    out = {}
    for name, meta in header.items():
        if name == "__metadata__":
            continue
        assert meta["dtype"] == "F32", (name, meta["dtype"])
        a, b = meta["data_offsets"]
        out[name] = np.frombuffer(body[a:b], dtype="<f4").reshape(meta["shape"]).astype(np.float64)
    return out


def conv(x, w, b, stride, pad):
    n, c, h, wd = x.shape
    o, _, k, _ = w.shape
    xp = np.pad(x, ((0, 0), (0, 0), (pad, pad), (pad, pad)))
    ho = (h + 2 * pad - k) // stride + 1
    wo = (wd + 2 * pad - k) // stride + 1
    cols = np.empty((n, c, k, k, ho, wo))
    for i in range(k):
        for j in range(k):
            cols[:, :, i, j] = xp[:, :, i : i + stride * ho : stride, j : j + stride * wo : stride]
    y = np.tensordot(cols, w, axes=([1, 2, 3], [1, 2, 3]))  # n, ho, wo, o
    y = y.transpose(0, 3, 1, 2)
    if b is not None:
        y = y + b[None, :, None, None]
    return y


def bn(x, t, name):
    g, beta = t[name + ".weight"], t[name + ".bias"]
    m, v = t[name + ".running_mean"], t[name + ".running_var"]
    s = g / np.sqrt(v + 1e-5)
    return (x - m[None, :, None, None]) * s[None, :, None, None] + beta[None, :, None, None]


def maxpool3s2(x):
    n, c, h, w = x.shape
    xp = np.pad(x, ((0, 0), (0, 0), (1, 1), (1, 1)), constant_values=-np.inf)
    ho, wo = (h - 1) // 2 + 1, (w - 1) // 2 + 1
    y = np.full((n, c, ho, wo), -np.inf)
    for i in range(3):
        for j in range(3):
            y = np.maximum(y, xp[:, :, i : i + 2 * ho : 2, j : j + 2 * wo : 2])
    return y


def relu(x):
    return np.maximum(x, 0.0)


def forward(t, x):
    x = relu(bn(conv(x, t["conv.0.weight"], t["conv.0.bias"], 1, 1), t, "conv.1"))
    x = maxpool3s2(x)
    cin = 64
    for layer, cout in enumerate([64, 128, 256, 512], start=1):
        for blk in range(2):
            p = "layer%d.%d" % (layer, blk)
            down = blk == 0 and layer > 1
            stride = 2 if down else 1
            y = relu(bn(conv(x, t[p + ".conv1.weight"], None, stride, 1), t, p + ".bn1"))
            y = bn(conv(y, t[p + ".conv2.weight"], None, 1, 1), t, p + ".bn2")
            if down or (blk == 0 and cin != cout):
                s = bn(conv(x, t[p + ".downsample.0.weight"], None, stride, 0), t, p + ".downsample.1")
            else:
                s = x
            x = relu(y + s)
        cin = cout
    x = x.mean(axis=(2, 3))  # 8x4 average pool
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def main():
    raw, crops, n, out = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
    t = load_safetensors(raw)
    x = np.fromfile(crops, dtype="<f4").reshape(n, 3, 128, 64).astype(np.float64)
    e = forward(t, x)
    e.astype("<f4").tofile(out)


if __name__ == "__main__":
    main()
