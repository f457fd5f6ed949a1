#!/usr/bin/env python3
"""Baseline for `tnt bench embed`: the same DeepSORT Market-1501 re-ID network in PyTorch (CPU),
on exactly the crops `tnt bench embed --dump DIR` wrote. Prints torch's crops/s and the cosine
similarity between torch's and tnt's embeddings. Run it in a throw-away venv with torch installed;
it is a measurement baseline, never a dependency of tnt.

usage: reid_torch_baseline.py CHECKPOINT.t7 DUMP_DIR [--batch 64] [--repeat 3] [--threads N]
"""
import argparse
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F


class BasicBlock(nn.Module):
    def __init__(self, c_in, c_out, is_downsample=False):
        super().__init__()
        self.is_downsample = is_downsample
        stride = 2 if is_downsample else 1
        self.conv1 = nn.Conv2d(c_in, c_out, 3, stride=stride, padding=1, bias=False)
        self.bn1 = nn.BatchNorm2d(c_out)
        self.conv2 = nn.Conv2d(c_out, c_out, 3, stride=1, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(c_out)
        if is_downsample or c_in != c_out:
            self.downsample = nn.Sequential(
                nn.Conv2d(c_in, c_out, 1, stride=stride, bias=False), nn.BatchNorm2d(c_out)
            )
        else:
            self.downsample = None

    def forward(self, x):
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        if self.downsample is not None:
            x = self.downsample(x)
        return F.relu(x + y)


def layer(c_in, c_out, down):
    return nn.Sequential(BasicBlock(c_in, c_out, down), BasicBlock(c_out, c_out))


class Net(nn.Module):
    def __init__(self):
        super().__init__()
        self.conv = nn.Sequential(
            nn.Conv2d(3, 64, 3, stride=1, padding=1),
            nn.BatchNorm2d(64),
            nn.ReLU(inplace=True),
            nn.MaxPool2d(3, 2, padding=1),
        )
        self.layer1 = layer(64, 64, False)
        self.layer2 = layer(64, 128, True)
        self.layer3 = layer(128, 256, True)
        self.layer4 = layer(256, 512, True)

    def forward(self, x):
        x = self.layer4(self.layer3(self.layer2(self.layer1(self.conv(x)))))
        x = x.mean(dim=(2, 3))
        return x / x.norm(p=2, dim=1, keepdim=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("checkpoint")
    ap.add_argument("dump")
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    if a.threads:
        torch.set_num_threads(a.threads)
    sd = torch.load(a.checkpoint, map_location="cpu", weights_only=False)["net_dict"]
    net = Net()
    missing, unexpected = net.load_state_dict(sd, strict=False)
    assert not missing, missing
    assert all(k.startswith("classifier.") for k in unexpected), unexpected
    net.eval()
    crops = np.fromfile(a.dump + "/crops.f32", dtype="<f4").reshape(-1, 3, 128, 64)
    ours = np.fromfile(a.dump + "/embeddings.f32", dtype="<f4").reshape(-1, 512)
    x = torch.from_numpy(crops.copy())
    with torch.inference_mode():
        net(x[: a.batch])  # warm-up
        times = []
        for _ in range(a.repeat):
            t = time.perf_counter()
            out = torch.cat([net(x[i : i + a.batch]) for i in range(0, len(x), a.batch)])
            times.append(time.perf_counter() - t)
    t = sorted(times)[len(times) // 2]
    cos = (out.numpy() * ours).sum(1) / (
        np.linalg.norm(out.numpy(), axis=1) * np.linalg.norm(ours, axis=1)
    )
    print(
        "torch %s, %d threads: %d crops, batch %d: %.1f crops/s; cosine to tnt min %.6f mean %.6f"
        % (torch.__version__, torch.get_num_threads(), len(x), a.batch, len(x) / t, cos.min(), cos.mean())
    )


if __name__ == "__main__":
    main()
