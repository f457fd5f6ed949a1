#!/usr/bin/env python3
"""Where do a tracker's missed ground-truth boxes lie? (analysis tool, not product code; numpy and
scipy in a throw-away venv).

Usage (from the repository root):
    tnt track ../shared/data/MOT17/train --out /tmp/tnt --frames second-half
    python scripts/reference/missed_boxes.py ../shared/data/MOT17/train /tmp/tnt second-half

Per frame, considered pedestrian gt boxes and tracker boxes are matched one to one (Hungarian on
IoU, IoU >= 0.5), as CLEAR MOT matches them. Every unmatched gt box is then put in one class, by
where it lies in its own gt track:

    never     no box of this gt identity is matched anywhere in the frames scored
    head      before the identity's first matched frame
    tail      after its last matched frame
    bridged   between two matched frames held by the same tracker id, which has a box here
              (an interpolated box too far off: IoU < 0.5)
    unlinked  between two matched frames held by different tracker ids, or by one id with no
              box here (a link the tracker missed or got wrong)

and flagged `+det` when a public detection covers it (IoU >= 0.5; that detection may have gone to
a neighbour).
Printed per sequence and in total, with the share of each class whose gt visibility is < 0.3.
"""
import collections
import glob
import os
import sys

import numpy as np
from scipy.optimize import linear_sum_assignment

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import read_seqinfo  # noqa: E402
from make_expectations import split_range  # noqa: E402
from oracle_linking import iou, load_gt  # noqa: E402


def iou_matrix(a, b):
    """IoU of every box of a (n x 4: x, y, w, h) with every box of b (m x 4)."""
    return np.array([iou(r, b) for r in a]).reshape(len(a), len(b))


def in_frames(rows, lo, hi):
    return rows[(rows[:, 0] >= lo) & (rows[:, 0] <= hi)]


def load(path):
    return np.loadtxt(path, delimiter=",", ndmin=2) if os.path.getsize(path) else np.zeros((0, 9))


def classify(gt_root, seq, trk_file, which):
    seq_dir = os.path.join(gt_root, seq)
    lo, hi = split_range(which, int(read_seqinfo(seq_dir)["seqLength"]))
    gt = in_frames(load_gt(gt_root, seq), lo, hi)
    det = in_frames(load(os.path.join(seq_dir, "det", "det.txt")), lo, hi)
    trk = in_frames(load(trk_file), lo, hi)
    by = lambda rows: {f: rows[rows[:, 0] == f] for f in np.unique(rows[:, 0])}
    T, D = by(trk), by(det)
    # (frame, gt id) -> (matched tracker id or None, covered by a detection, visibility)
    state = {}
    for f, g in by(gt).items():
        held = [None] * len(g)
        t = T.get(f)
        if t is not None and len(t):
            m = iou_matrix(g[:, 2:6], t[:, 2:6])
            for i, j in zip(*linear_sum_assignment(-m)):
                if m[i, j] >= 0.5:
                    held[i] = int(t[j, 1])
        d = D.get(f)
        cov = (iou_matrix(g[:, 2:6], d[:, 2:6]) >= 0.5).any(1) if d is not None else np.zeros(len(g), bool)
        for i, r in enumerate(g):
            state[(f, int(r[1]))] = (held[i], bool(cov[i]), r[8])
    tracks = collections.defaultdict(list)
    for (f, gid), s in state.items():
        tracks[gid].append((f, s))
    counts, low = collections.Counter(), collections.Counter()
    for gid, rows in tracks.items():
        rows.sort(key=lambda x: x[0])
        hit = [k for k, (_, s) in enumerate(rows) if s[0] is not None]
        for k, (f, (held, cov, vis)) in enumerate(rows):
            if held is not None:
                continue
            if not hit:
                c = "never"
            elif k < hit[0]:
                c = "head"
            elif k > hit[-1]:
                c = "tail"
            else:
                a = max(h for h in hit if h < k)
                b = min(h for h in hit if h > k)
                ta, tb = rows[a][1][0], rows[b][1][0]
                t = T.get(f)
                boxed = t is not None and (t[:, 1] == ta).any()
                c = "bridged" if ta == tb and boxed else "unlinked"
            if cov:
                c += "+det"
            counts[c] += 1
            low[c] += vis < 0.3
    return counts, low, len(gt)


def main():
    gt_root, trk_dir, which = sys.argv[1], sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else "all"
    total, total_low, total_gt = collections.Counter(), collections.Counter(), 0
    order = ["never", "head", "tail", "bridged", "unlinked"]
    order += [o + "+det" for o in order]
    for trk_file in sorted(glob.glob(os.path.join(trk_dir, "*.txt"))):
        seq = os.path.basename(trk_file)[:-4]
        if not os.path.isdir(os.path.join(gt_root, seq, "gt")):
            continue
        c, low, n = classify(gt_root, seq, trk_file, which)
        total.update(c)
        total_low.update(low)
        total_gt += n
        print(seq, n, "gt boxes, missed:", " ".join(f"{k} {c[k]}" for k in order if c[k]))
    missed = sum(total.values())
    print(f"all: {total_gt} gt boxes, {missed} missed ({100 * missed / max(total_gt, 1):.1f}%)")
    for k in order:
        if total[k]:
            print(f"  {k:14} {total[k]:6}  {100 * total[k] / max(missed, 1):5.1f}% of missed, "
                  f"{100 * total_low[k] / total[k]:5.1f}% with visibility < 0.3")


if __name__ == "__main__":
    main()
