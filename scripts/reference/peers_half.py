#!/usr/bin/env python3
"""Peer trackers on a half of each MOT17 sequence, restarted at the half's first frame (the protocol of
../shared/data/README.md), for comparison with `tnt track --frames second-half` in the same harness.

    /work/venv-ref/bin/python scripts/reference/peers_half.py --half second-half --out /tmp/peers

Writes <out>/sort/<SEQ>.txt and <out>/bytetrack/<SEQ>.txt (original frame numbers) and prints the
wall time and frames/s of each tracker (tracking loop only, files parsed beforehand).
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import read_seqinfo  # noqa: E402
from run_trackers import load_det_array  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared", "data", "MOT17", "train")


def sort_run(seq_dir, first, last):
    from sort import tracker as sort_tracker
    frames, boxes, scores = load_det_array(seq_dir)
    sort_tracker.KalmanBoxTracker.count = 0
    trk = sort_tracker.SortTracker(max_age=1, min_hits=3, iou_threshold=0.3)
    rows = []
    for frame in range(first, last + 1):
        m = frames == frame
        b = boxes[m]
        dets = np.column_stack([b[:, 0], b[:, 1], b[:, 0] + b[:, 2], b[:, 1] + b[:, 3], scores[m],
                                np.zeros(len(b))]) if len(b) else np.empty((0, 6))
        for x1, y1, x2, y2, tid, _c, conf in trk.update(dets, None):
            rows.append((frame, int(tid), x1, y1, x2 - x1, y2 - y1, conf))
    return rows


def byte_run(seq_dir, first, last):
    from cjm_byte_track.core import BYTETracker
    info = read_seqinfo(seq_dir)
    hw = (int(info["imHeight"]), int(info["imWidth"]))
    frames, boxes, scores = load_det_array(seq_dir)
    trk = BYTETracker(track_thresh=0.25, track_buffer=30, match_thresh=0.8, frame_rate=int(info["frameRate"]))
    rows = []
    for frame in range(first, last + 1):
        m = frames == frame
        b = boxes[m]
        dets = np.column_stack([b[:, 0], b[:, 1], b[:, 0] + b[:, 2], b[:, 1] + b[:, 3], scores[m]]) \
            if len(b) else np.empty((0, 5))
        for t in trk.update(dets, hw, hw):
            x, y, w, h = t.tlwh
            rows.append((frame, int(t.track_id), x, y, w, h, float(t.score)))
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--half", default="second-half", choices=["first-half", "second-half", "all"])
    ap.add_argument("--out", required=True)
    ap.add_argument("--root", default=ROOT)
    a = ap.parse_args()
    seqs = sorted(s for s in os.listdir(a.root) if os.path.isfile(os.path.join(a.root, s, "seqinfo.ini")))
    for name, fn in [("sort", sort_run), ("bytetrack", byte_run)]:
        os.makedirs(os.path.join(a.out, name), exist_ok=True)
        total, nfr = 0.0, 0
        for s in seqs:
            d = os.path.join(a.root, s)
            L = int(read_seqinfo(d)["seqLength"])
            h = L // 2
            first, last = {"first-half": (1, h), "second-half": (h + 1, L), "all": (1, L)}[a.half]
            t0 = time.perf_counter()
            rows = fn(d, first, last)
            total += time.perf_counter() - t0
            nfr += last - first + 1
            rows.sort(key=lambda r: (r[0], r[1]))
            with open(os.path.join(a.out, name, s + ".txt"), "w") as f:
                for fr, tid, x, y, w, hh, c in rows:
                    if w > 0 and hh > 0:
                        f.write("%d,%d,%.2f,%.2f,%.2f,%.2f,%.3f,-1,-1,-1\n" % (fr, tid, x, y, w, hh, c))
        print("%-10s %d frames in %.2f s (%.0f frames/s)" % (name, nfr, total, nfr / total))


if __name__ == "__main__":
    main()
