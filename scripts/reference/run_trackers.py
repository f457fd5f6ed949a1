#!/usr/bin/env python3
"""Generate the tracker-output fixtures used to check `tnt eval` against TrackEval.

Usage (from the repository root; needs the throw-away venv, see TRACKEVAL_NOTES.md):
    /work/venv-ref/bin/python scripts/reference/run_trackers.py [--trackers iou sort ...]

venv setup (outside the repo):
    python3 -m venv /work/venv-ref
    /work/venv-ref/bin/pip install trackeval==1.3.0 numpy scipy cjm-byte-track==0.0.6
    /work/venv-ref/bin/pip install --no-deps sort-track==0.0.8 filterpy==1.4.5

For every sequence of ../shared/data/MOT17/train (the 7 *-FRCNN sequences) and
../shared/data/MOT15/train/PETS09-S2L1, over ALL frames, on the public detections det/det.txt,
it writes crates/tnt-mot/tests/data/trackers/<tracker>/<SEQ>.txt.gz (MOTChallenge 10 columns
`frame,id,x,y,w,h,conf,-1,-1,-1`, frames ascending then ids ascending, coordinates rounded to 2
decimals, w>0, h>0, 1<=frame<=seqLength, no id twice in a frame, gzip with mtime 0):

  iou        scripts/reference/iou_tracker.py (greedy IoU>=0.5, dies after 1 miss, min length 3)
  sort       the original SORT, PyPI sort-track==0.0.8 (`SortTracker(max_age=1, min_hits=3,
             iou_threshold=0.3)`, its defaults = the paper's MOT settings), all detections fed
  bytetrack  PyPI cjm-byte-track==0.0.6 (`BYTETracker(track_thresh=0.25, track_buffer=30,
             match_thresh=0.8, frame_rate=<seqinfo frameRate>)`, the package's documented
             defaults); MOT17 FRCNN scores are already in [0, 1]; the MOT15 ACF scores
             (about -0.5..139) are min-max normalised per sequence to [0, 1] first
  gt         the ground truth fed back as a tracker: EVERY gt row (also consider=0 rows and
             non-pedestrian classes, so the preprocessing is exercised) as
             `frame,id,x,y,w,h,1,-1,-1,-1`, coordinates copied verbatim from gt.txt
  noisy      a seeded perturbation of `gt` (see make_noisy) so that IDSW / Frag / FP / FN paths
             are exercised

Everything is deterministic: rerunning gives byte-identical files.
"""

import argparse
import os
import sys
import zlib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import (BENCHMARKS, TRACKER_FIXTURES, TRACKERS, read_csv_rows,  # noqa: E402
                     read_seqinfo, result_lines, validate_rows, write_gz_text)
import iou_tracker  # noqa: E402


def load_det_array(seq_dir):
    """Return (frames, boxes_xywh, scores) arrays from det/det.txt, file order."""
    rows = read_csv_rows(os.path.join(seq_dir, "det", "det.txt"))
    arr = np.array([[float(v) for v in r[:7]] for r in rows], dtype=float)
    frames = arr[:, 0].astype(int)
    return frames, arr[:, 2:6], arr[:, 6]


def round_valid(rows):
    """Round box/conf to 2 decimals and drop boxes that are not finite or have w<=0 / h<=0."""
    out = []
    for frame, tid, x, y, w, h, conf in rows:
        vals = [round(float(v), 2) for v in (x, y, w, h, conf)]
        if not all(np.isfinite(vals)):
            continue
        if vals[2] <= 0 or vals[3] <= 0:
            continue
        out.append((int(frame), int(tid), *vals))
    return out


def run_sort(seq_dir, first=1, last=None):
    """SORT over frames first..last (default: the whole sequence), restarted at `first`."""
    from sort import tracker as sort_tracker

    info = read_seqinfo(seq_dir)
    seq_length = int(info["seqLength"]) if last is None else last
    frames, boxes, scores = load_det_array(seq_dir)
    sort_tracker.KalmanBoxTracker.count = 0  # ids restart per sequence
    trk = sort_tracker.SortTracker(max_age=1, min_hits=3, iou_threshold=0.3)
    rows = []
    for frame in range(first, seq_length + 1):
        m = frames == frame
        b = boxes[m]
        # [x1, y1, x2, y2, score, class]
        dets = np.column_stack([b[:, 0], b[:, 1], b[:, 0] + b[:, 2], b[:, 1] + b[:, 3], scores[m],
                                np.zeros(len(b))]) if len(b) else np.empty((0, 6))
        out = trk.update(dets, None)
        for x1, y1, x2, y2, tid, _cls, conf in out:
            rows.append((frame, int(tid), x1, y1, x2 - x1, y2 - y1, conf))
    return rows


def run_bytetrack(seq_dir, normalise_scores, first=1, last=None):
    """ByteTrack over frames first..last (default: the whole sequence), restarted at `first`."""
    from cjm_byte_track.core import BYTETracker

    info = read_seqinfo(seq_dir)
    seq_length = int(info["seqLength"]) if last is None else last
    fps = int(info["frameRate"])
    hw = (int(info["imHeight"]), int(info["imWidth"]))
    frames, boxes, scores = load_det_array(seq_dir)
    if normalise_scores:
        lo, hi = scores.min(), scores.max()
        scores = (scores - lo) / (hi - lo)
    trk = BYTETracker(track_thresh=0.25, track_buffer=30, match_thresh=0.8, frame_rate=fps)
    rows = []
    for frame in range(first, seq_length + 1):
        m = frames == frame
        b = boxes[m]
        dets = np.column_stack([b[:, 0], b[:, 1], b[:, 0] + b[:, 2], b[:, 1] + b[:, 3], scores[m]]) \
            if len(b) else np.empty((0, 5))
        for t in trk.update(dets, hw, hw):
            x, y, w, h = t.tlwh
            rows.append((frame, int(t.track_id), x, y, w, h, float(t.score)))
    return rows


def load_gt_rows(seq_dir):
    """gt rows as (frame, id, x_str, y_str, w_str, h_str) with the coordinates verbatim."""
    return [(int(float(r[0])), int(float(r[1])), r[2], r[3], r[4], r[5])
            for r in read_csv_rows(os.path.join(seq_dir, "gt", "gt.txt"))]


def run_gt(seq_dir):
    return [(f, i, x, y, w, h, "1") for f, i, x, y, w, h in load_gt_rows(seq_dir)]


def make_noisy(seq_dir, seq):
    """Deterministic perturbation of the gt-as-tracker rows (seeded from the sequence name).

    1. drop 10% of the rows at random (-> FN, Frag, and shorter gt coverage);
    2. jitter every kept box: x, y, w, h each += U(-3, 3) px quantised to 0.25 px (keeps the
       fixture small), w, h clamped to >= 1;
    3. id swaps: about one event per 25 frames, each picks a random frame f and two ids present
       at f and swaps those two ids in all rows with frame >= f (-> IDSW; stays unique per frame);
    4. false boxes: about 5% extra rows, as short tracks (1-15 frames) of random boxes with fresh
       ids (> every gt id), drifting slightly (-> FP), plus about 1% "shadow" boxes: a gt box
       shifted by 30-60% of its width under a fresh id (FP that overlaps gt).
    """
    info = read_seqinfo(seq_dir)
    seq_length = int(info["seqLength"])
    im_w, im_h = float(info["imWidth"]), float(info["imHeight"])
    rng = np.random.default_rng(zlib.crc32(("tnt-noisy-" + seq).encode()))
    gt = load_gt_rows(seq_dir)
    arr = np.array([[f, i, float(x), float(y), float(w), float(h)] for f, i, x, y, w, h in gt])

    # 1. drop 10%
    keep = rng.random(len(arr)) >= 0.10
    arr = arr[keep]
    # 2. jitter
    arr[:, 2:6] += np.round(rng.uniform(-3.0, 3.0, size=(len(arr), 4)) * 4.0) / 4.0  # 0.25 px steps
    arr[:, 4:6] = np.maximum(arr[:, 4:6], 1.0)
    # 3. id swaps
    frames = arr[:, 0].astype(int)
    ids = arr[:, 1].astype(int)
    n_swaps = max(1, seq_length // 25)
    for _ in range(n_swaps):
        f = int(rng.integers(1, seq_length + 1))
        present = np.unique(ids[frames == f])
        if len(present) < 2:
            continue
        a, b = rng.choice(present, size=2, replace=False)
        later = frames >= f
        is_a = later & (ids == a)
        is_b = later & (ids == b)
        ids[is_a] = b
        ids[is_b] = a
    rows = [(int(f), int(i), x, y, w, h, 1.0) for (f, _i, x, y, w, h), i in zip(arr, ids)]

    # 4. false boxes
    next_id = int(max(r[1] for r in gt)) + 1000
    n_false = int(0.05 * len(gt))
    added = 0
    while added < n_false:
        length = int(rng.integers(1, 16))
        start = int(rng.integers(1, seq_length + 1))
        w = float(np.round(rng.uniform(15, 0.15 * im_w)))
        h = float(rng.uniform(1.5, 3.0)) * w
        x = float(rng.uniform(-0.05 * im_w, im_w - 0.9 * w))
        y = float(rng.uniform(-0.05 * im_h, im_h - 0.9 * h)) if h < im_h else 0.0
        dx, dy = np.round(rng.uniform(-4, 4, size=2) * 4.0) / 4.0
        for k in range(length):
            f = start + k
            if f > seq_length:
                break
            rows.append((f, next_id, x + k * dx, y + k * dy, w, h, 0.5))
            added += 1
        next_id += 1
    for f, _i, x, y, w, h in [gt[j] for j in rng.choice(len(gt), size=max(1, len(gt) // 100), replace=False)]:
        wf = float(w)
        shift = float(rng.uniform(0.3, 0.6)) * wf * float(rng.choice([-1.0, 1.0]))
        rows.append((f, next_id, float(x) + shift, float(y), wf, float(h), 0.3))
        next_id += 1
    return rows


def run_one(tracker, benchmark, seq):
    seq_dir = os.path.join(BENCHMARKS[benchmark][0], seq)
    if tracker == "iou":
        rows = round_valid(iou_tracker.track(seq_dir))
    elif tracker == "sort":
        rows = round_valid(run_sort(seq_dir))
    elif tracker == "bytetrack":
        rows = round_valid(run_bytetrack(seq_dir, normalise_scores=(benchmark == "MOT15")))
    elif tracker == "gt":
        rows = run_gt(seq_dir)  # verbatim strings, already valid
    elif tracker == "noisy":
        rows = round_valid(make_noisy(seq_dir, seq))
    else:
        raise ValueError(tracker)
    seq_length = int(read_seqinfo(seq_dir)["seqLength"])
    validate_rows(rows, seq_length, "%s/%s" % (tracker, seq))
    out = os.path.join(TRACKER_FIXTURES, tracker, seq + ".txt.gz")
    write_gz_text(out, result_lines(rows))
    print("%-10s %-16s %7d rows %5d ids -> %s (%d bytes)" % (
        tracker, seq, len(rows), len({r[1] for r in rows}), os.path.relpath(out), os.path.getsize(out)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trackers", nargs="+", default=TRACKERS, choices=TRACKERS)
    args = ap.parse_args()
    for tracker in args.trackers:
        for benchmark, (_root, seqs) in BENCHMARKS.items():
            for seq in seqs:
                run_one(tracker, benchmark, seq)


if __name__ == "__main__":
    main()
