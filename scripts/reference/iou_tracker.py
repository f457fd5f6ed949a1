#!/usr/bin/env python3
"""A simple greedy frame-to-frame IoU tracker (test-fixture generator, not product code).

Usage (from the repository root):
    /work/venv-ref/bin/python scripts/reference/iou_tracker.py <SEQ_DIR> <OUT.txt> [--min-score S]

Reads <SEQ_DIR>/det/det.txt (frame,-1,x,y,w,h,conf,...) and <SEQ_DIR>/seqinfo.ini, writes MOTChallenge
10-column results `frame,id,x,y,w,h,conf,-1,-1,-1` (plain text; run_trackers.py writes the gzipped
fixtures by importing `track()`).

Algorithm (deliberately simple and fully deterministic):
  * detections with conf < min_score are dropped (default: keep all, min_score = -inf), as are
    boxes with w <= 0 or h <= 0;
  * frame t: for every (active track, detection) pair compute IoU(last box of track, det box);
    candidate pairs are those with IoU >= 0.5; they are taken greedily, highest IoU first (ties:
    lower track index, then lower detection index in file order), each track and detection at
    most once;
  * a matched track appends the detection; an active track with no match in frame t dies
    immediately (tracks die after 1 missed frame, no re-identification);
  * every unmatched detection starts a new track;
  * at the end, tracks shorter than min_len (3) frames are discarded; the remaining tracks get ids
    1, 2, 3, ... in order of (first frame, creation order). Output boxes are the detection boxes.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import read_csv_rows, read_seqinfo, result_lines  # noqa: E402

IOU_THRESHOLD = 0.5
MIN_LEN = 3


def iou_xywh(a, b):
    """Plain IoU of two (x, y, w, h) boxes."""
    ax1, ay1, ax2, ay2 = a[0], a[1], a[0] + a[2], a[1] + a[3]
    bx1, by1, bx2, by2 = b[0], b[1], b[0] + b[2], b[1] + b[3]
    iw = min(ax2, bx2) - max(ax1, bx1)
    ih = min(ay2, by2) - max(ay1, by1)
    if iw <= 0 or ih <= 0:
        return 0.0
    inter = iw * ih
    union = a[2] * a[3] + b[2] * b[3] - inter
    return inter / union if union > 0 else 0.0


def load_dets(seq_dir, min_score=float("-inf")):
    """Return {frame: [(x, y, w, h, conf), ...]} in file order."""
    dets = {}
    for row in read_csv_rows(os.path.join(seq_dir, "det", "det.txt")):
        frame = int(float(row[0]))
        x, y, w, h, conf = (float(v) for v in row[2:7])
        if conf < min_score or w <= 0 or h <= 0:
            continue
        dets.setdefault(frame, []).append((x, y, w, h, conf))
    return dets


def track(seq_dir, min_score=float("-inf"), iou_threshold=IOU_THRESHOLD, min_len=MIN_LEN):
    """Run the tracker on one sequence; returns rows (frame, id, x, y, w, h, conf)."""
    seq_length = int(read_seqinfo(seq_dir)["seqLength"])
    dets = load_dets(seq_dir, min_score)
    finished = []  # list of (creation index, track); a track is a list of (frame, det)
    active = []
    created = 0
    for frame in range(1, seq_length + 1):
        frame_dets = dets.get(frame, [])
        pairs = []
        for ti, (_cid, trk) in enumerate(active):
            last = trk[-1][1]
            for di, det in enumerate(frame_dets):
                iou = iou_xywh(last, det)
                if iou >= iou_threshold:
                    pairs.append((-iou, ti, di))
        pairs.sort()
        used_t, used_d = set(), set()
        for _neg_iou, ti, di in pairs:
            if ti in used_t or di in used_d:
                continue
            used_t.add(ti)
            used_d.add(di)
            active[ti][1].append((frame, frame_dets[di]))
        next_active = []
        for ti, entry in enumerate(active):
            (next_active if ti in used_t else finished).append(entry)
        for di, det in enumerate(frame_dets):
            if di not in used_d:
                next_active.append((created, [(frame, det)]))
                created += 1
        active = next_active
    finished.extend(active)
    # Creation order is (first frame, detection order), so sorting on it gives the id order.
    kept = sorted((entry for entry in finished if len(entry[1]) >= min_len), key=lambda e: e[0])
    rows = []
    for new_id, (_cid, trk) in enumerate(kept, start=1):
        for frame, (x, y, w, h, conf) in trk:
            rows.append((frame, new_id, x, y, w, h, conf))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("seq_dir")
    ap.add_argument("out")
    ap.add_argument("--min-score", type=float, default=float("-inf"))
    args = ap.parse_args()
    rows = track(args.seq_dir, args.min_score)
    with open(args.out, "w") as fp:
        fp.write(result_lines(rows))
    print("%s: %d rows, %d tracks" % (args.out, len(rows), len({r[1] for r in rows})))


if __name__ == "__main__":
    main()
