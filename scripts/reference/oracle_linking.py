#!/usr/bin/env python3
"""Perfect linking of a tracker's tracklets by ground truth: an upper bound for the linking stage
(analysis tool, not product code; numpy and scipy in a throw-away venv).

Usage (from the repository root):
    tnt track ../shared/data/MOT17/train --out /tmp/tk --frames second-half \
        --set 'linking="none"' --set interpolate=false --set smooth=0
    python scripts/reference/oracle_linking.py /tmp/tk ../shared/data/MOT17/train /tmp/oracle
    tnt eval --gt ../shared/data/MOT17/train --tracker /tmp/oracle --frames second-half

With `linking = "none"` every tracklet is its own output track. In each frame the tracks are matched to
the considered pedestrian gt boxes (Hungarian on IoU, IoU >= 0.5). A track whose most frequent
gt identity covers at least half of its boxes takes that identity; any other track keeps an
identity of its own. Tracks with one identity are merged (the first box wins in a frame both
hold), and every gap is filled by linear interpolation.
"""
import collections
import glob
import os
import sys

import numpy as np
from scipy.optimize import linear_sum_assignment


def iou(a, b):
    """IoU of box a (x, y, w, h) with each row of b."""
    ix = np.clip(np.minimum(a[0] + a[2], b[:, 0] + b[:, 2]) - np.maximum(a[0], b[:, 0]), 0, None)
    iy = np.clip(np.minimum(a[1] + a[3], b[:, 1] + b[:, 3]) - np.maximum(a[1], b[:, 1]), 0, None)
    inter = ix * iy
    return inter / (a[2] * a[3] + b[:, 2] * b[:, 3] - inter)


def load_gt(gt_root, seq):
    """The considered pedestrian rows of `seq`'s gt.txt under `gt_root`."""
    gt = np.loadtxt(os.path.join(gt_root, seq, "gt", "gt.txt"), delimiter=",", ndmin=2)
    return gt[(gt[:, 6] == 1) & (gt[:, 7] == 1)]


def identities(tracks, gt):
    """The gt identity of every track id in `tracks` (rows frame, id, x, y, w, h, ...): the one
    matched (per frame, Hungarian on IoU, IoU >= 0.5) to at least half of its boxes, else None."""
    by_frame = collections.defaultdict(list)
    for r in gt:
        by_frame[int(r[0])].append(r)
    votes = collections.defaultdict(collections.Counter)
    for fr in np.unique(tracks[:, 0]).astype(int):
        t = tracks[tracks[:, 0] == fr]
        g = np.array(by_frame.get(fr, []))
        if len(g) == 0:
            continue
        m = np.array([iou(row[2:6], g[:, 2:6]) for row in t])
        for i, j in zip(*linear_sum_assignment(-m)):
            if m[i, j] >= 0.5:
                votes[int(t[i, 1])][int(g[j, 1])] += 1
    lengths = collections.Counter(tracks[:, 1].astype(int))
    ids = {}
    for tid in sorted(lengths):
        best = votes[tid].most_common(1)
        ids[tid] = best[0][0] if best and best[0][1] >= 0.5 * lengths[tid] else None
    return ids


def filled_rows(boxes):
    """Rows (frame, id, x, y, w, h) of `boxes` ({id: {frame: box}}), sorted, every gap between
    two of an id's frames filled by linear interpolation."""
    rows = []
    for nid, d in boxes.items():
        frames = sorted(d)
        for a, b in zip(frames, frames[1:] + [None]):
            rows.append((a, nid, *d[a]))
            if b is not None:
                for k in range(a + 1, b):
                    w = (k - a) / (b - a)
                    rows.append((k, nid, *((1 - w) * d[a] + w * d[b])))
    return sorted(rows)


def write_rows(path, rows):
    """Writes rows (frame, id, x, y, w, h) as a MOTChallenge tracker file."""
    with open(path, "w") as out:
        for r in rows:
            out.write("%d,%d,%.2f,%.2f,%.2f,%.2f,1,-1,-1,-1\n" % r)


def link(tracks, gt):
    """Rows (frame, id, x, y, w, h) of the perfectly linked tracks."""
    label, fresh = {}, 10**6
    for tid, g in identities(tracks, gt).items():
        if g is not None:
            label[tid] = g
        else:
            label[tid], fresh = fresh, fresh + 1
    boxes = collections.defaultdict(dict)
    for r in tracks:
        boxes[label[int(r[1])]].setdefault(int(r[0]), r[2:6])
    return filled_rows(boxes)


def main():
    trk_dir, gt_root, out_dir = sys.argv[1:4]
    os.makedirs(out_dir, exist_ok=True)
    for path in sorted(glob.glob(os.path.join(trk_dir, "*.txt"))):
        seq = os.path.basename(path)[:-4]
        tracks = np.loadtxt(path, delimiter=",", ndmin=2)
        write_rows(os.path.join(out_dir, seq + ".txt"), link(tracks, load_gt(gt_root, seq)))


if __name__ == "__main__":
    main()
