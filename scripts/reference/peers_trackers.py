#!/usr/bin/env python3
"""Roboflow's `trackers` package (SORT, ByteTrack, OC-SORT, BoT-SORT) on a half of each MOT17
sequence, restarted at the half's first frame (the protocol of ../shared/data/README.md), for
comparison with `tnt track --frames second-half` in the same harness. Analysis tool, not product
code: `pip install trackers==2.6.1` in a throw-away venv.

    python scripts/reference/peers_trackers.py --half second-half --out /tmp/peers
    tnt eval --gt ../shared/data/MOT17/train --frames second-half \
        --tracker /tmp/peers/rf-sort --tracker /tmp/peers/rf-bytetrack \
        --tracker /tmp/peers/rf-ocsort --tracker /tmp/peers/rf-botsort

Each tracker runs with the package's documented defaults and the sequence's frame rate, on the
public detections only (no frames: BoT-SORT's camera-motion compensation is off, and it has no
re-ID). Writes <out>/rf-<tracker>/<SEQ>.txt (original frame numbers, the boxes the tracker
reports per frame) and prints each tracker's wall time and frames/s (tracking loop only, files
parsed beforehand).
"""
import argparse
import importlib.metadata
import os
import sys
import time

import numpy as np
import supervision as sv
import trackers

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import read_seqinfo, result_lines, split_frames  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared", "data", "MOT17", "train")

MAKERS = {
    "sort": lambda fps: trackers.SORTTracker(frame_rate=fps),
    "bytetrack": lambda fps: trackers.ByteTrackTracker(frame_rate=fps),
    "ocsort": lambda fps: trackers.OCSORTTracker(frame_rate=fps),
    "botsort": lambda fps: trackers.BoTSORTTracker(frame_rate=fps, enable_cmc=False),
}


def load_det(path, first, last):
    """{frame: (xyxy, conf)} for frames first..=last."""
    d = np.loadtxt(path, delimiter=",", ndmin=2)
    out = {}
    for f in range(first, last + 1):
        r = d[d[:, 0] == f]
        xyxy = np.stack([r[:, 2], r[:, 3], r[:, 2] + r[:, 4], r[:, 3] + r[:, 5]], axis=1) if len(r) else np.zeros((0, 4))
        out[f] = (xyxy.astype(np.float32), r[:, 6].astype(np.float32))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--half", default="second-half", choices=["first-half", "second-half", "all"])
    ap.add_argument("--out", required=True)
    ap.add_argument("--root", default=ROOT)
    ap.add_argument("--trackers", nargs="+", default=list(MAKERS), choices=list(MAKERS))
    a = ap.parse_args()
    seqs = sorted(s for s in os.listdir(a.root) if os.path.isfile(os.path.join(a.root, s, "seqinfo.ini")))
    data = {}
    for s in seqs:
        d = os.path.join(a.root, s)
        info = read_seqinfo(d)
        first, last = split_frames(int(info["seqLength"]), a.half)
        data[s] = (float(info["frameRate"]), load_det(os.path.join(d, "det", "det.txt"), first, last))
    print("trackers", importlib.metadata.version("trackers"))
    for name in a.trackers:
        os.makedirs(os.path.join(a.out, "rf-" + name), exist_ok=True)
        total, nfr = 0.0, 0
        for s in seqs:
            fps, dets = data[s]
            tr = MAKERS[name](fps)
            rows = []
            t0 = time.perf_counter()
            for f, (xyxy, conf) in dets.items():
                det = sv.Detections(xyxy=xyxy, confidence=conf, class_id=np.zeros(len(conf), dtype=int))
                res = tr.update(det)
                for (x1, y1, x2, y2), tid in zip(res.xyxy, res.tracker_id):
                    if tid >= 0 and x2 > x1 and y2 > y1:
                        rows.append((f, int(tid) + 1, x1, y1, x2 - x1, y2 - y1, 1.0))
            total += time.perf_counter() - t0
            nfr += len(dets)
            with open(os.path.join(a.out, "rf-" + name, s + ".txt"), "w") as fo:
                fo.write(result_lines(rows))
        print("%-10s %d frames in %.2f s (%.0f frames/s)" % (name, nfr, total, nfr / total))


if __name__ == "__main__":
    main()
