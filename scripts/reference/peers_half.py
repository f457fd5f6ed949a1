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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import read_seqinfo, split_frames  # noqa: E402
from run_trackers import run_bytetrack, run_sort  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared", "data", "MOT17", "train")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--half", default="second-half", choices=["first-half", "second-half", "all"])
    ap.add_argument("--out", required=True)
    ap.add_argument("--root", default=ROOT)
    a = ap.parse_args()
    seqs = sorted(s for s in os.listdir(a.root) if os.path.isfile(os.path.join(a.root, s, "seqinfo.ini")))
    trackers = [("sort", run_sort), ("bytetrack", lambda d, a, b: run_bytetrack(d, False, a, b))]
    for name, fn in trackers:
        os.makedirs(os.path.join(a.out, name), exist_ok=True)
        total, nfr = 0.0, 0
        for s in seqs:
            d = os.path.join(a.root, s)
            first, last = split_frames(int(read_seqinfo(d)["seqLength"]), a.half)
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
