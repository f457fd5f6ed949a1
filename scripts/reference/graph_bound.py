#!/usr/bin/env python3
"""How good can linking decisions on tnt's own tracklet graph be? (analysis tool, not product code;
numpy and scipy in a throw-away venv).

Usage (from the repository root):
    tnt track ../shared/data/MOT17/train --out /tmp/tnt --frames second-half --graph /tmp/graph
    python scripts/reference/graph_bound.py /tmp/graph ../shared/data/MOT17/train /tmp/bound
    tnt eval --gt ../shared/data/MOT17/train --frames second-half \
        --tracker /tmp/bound/chosen --tracker /tmp/bound/graph --tracker /tmp/bound/all

Each tracklet of the graph files takes the gt identity that covers at least half of its boxes
(per frame, Hungarian on IoU, IoU >= 0.5, considered pedestrians only), as in oracle_linking.py.
Three outputs are written, all by the same code (the earliest tracklet wins a frame two of a chain
hold; gaps filled linearly), so only the links differ:

    chosen  the links tnt chose (the graph files' `C` lines)
    graph   perfect decisions on tnt's graph: consecutive tracklets of one identity are linked
            when the graph has an edge between them
    all     perfect linking of every tracklet, edge or not (oracle_linking.py's bound)
"""
import collections
import glob
import os
import sys

import numpy as np
from scipy.optimize import linear_sum_assignment

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from oracle_linking import iou  # noqa: E402


def read_graph(path):
    """Tracklet boxes {k: [(frame, x, y, w, h)]}, edges {(i, j)} and the chosen chains."""
    boxes, edges, chains = collections.defaultdict(list), set(), []
    with open(path) as f:
        for line in f:
            p = line.split()
            if not p or p[0].startswith("#"):
                continue
            if p[0] == "T":
                boxes[int(p[1])].append((int(p[2]), *map(float, p[3:7])))
            elif p[0] == "E":
                edges.add((int(p[1]), int(p[2])))
            elif p[0] == "C":
                chains.append([int(x) for x in p[2:]])
    return boxes, edges, chains


def identities(boxes, gt):
    """The gt identity of every tracklet, or None."""
    gt_by_frame = collections.defaultdict(list)
    for r in gt:
        gt_by_frame[int(r[0])].append(r)
    by_frame = collections.defaultdict(list)
    for k, bs in boxes.items():
        for b in bs:
            by_frame[b[0]].append((k, np.array(b[1:])))
    votes = collections.defaultdict(collections.Counter)
    for fr, rows in by_frame.items():
        g = np.array(gt_by_frame.get(fr, []))
        if len(g) == 0:
            continue
        m = np.array([iou(b, g[:, 2:6]) for _, b in rows])
        for i, j in zip(*linear_sum_assignment(-m)):
            if m[i, j] >= 0.5:
                votes[rows[i][0]][int(g[j, 1])] += 1
    ids = {}
    for k, bs in boxes.items():
        best = votes[k].most_common(1)
        ids[k] = best[0][0] if best and 2 * best[0][1] >= len(bs) else None
    return ids


def perfect_chains(boxes, ids, allowed):
    """Chains linking consecutive tracklets of each identity where `allowed(a, b)`."""
    by_id = collections.defaultdict(list)
    for k, g in ids.items():
        if g is not None:
            by_id[g].append(k)
    succ = {}
    for ks in by_id.values():
        ks.sort(key=lambda k: boxes[k][0][0])
        for a, b in zip(ks, ks[1:]):
            if allowed(a, b):
                succ[a] = b
    heads = set(boxes) - set(succ.values())
    chains = []
    for k in sorted(heads):
        c = [k]
        while c[-1] in succ:
            c.append(succ[c[-1]])
        chains.append(c)
    return chains


def write(path, boxes, chains):
    """MOTChallenge rows of the chains, gaps filled linearly."""
    rows = []
    for cid, chain in enumerate(chains, 1):
        at = {}
        for k in sorted(chain, key=lambda k: boxes[k][0][0]):
            for b in boxes[k]:
                at.setdefault(b[0], np.array(b[1:]))
        frames = sorted(at)
        for a, b in zip(frames, frames[1:]):
            for q in range(a + 1, b):
                w = (q - a) / (b - a)
                at[q] = (1 - w) * at[a] + w * at[b]
        rows.extend((f, cid, *at[f]) for f in at)
    with open(path, "w") as out:
        for r in sorted(rows):
            out.write("%d,%d,%.2f,%.2f,%.2f,%.2f,1,-1,-1,-1\n" % r)


def main():
    graph_dir, gt_root, out_dir = sys.argv[1:4]
    for v in ("chosen", "graph", "all"):
        os.makedirs(os.path.join(out_dir, v), exist_ok=True)
    for path in sorted(glob.glob(os.path.join(graph_dir, "*.txt"))):
        seq = os.path.basename(path)[:-4]
        gt = np.loadtxt(os.path.join(gt_root, seq, "gt", "gt.txt"), delimiter=",", ndmin=2)
        gt = gt[(gt[:, 6] == 1) & (gt[:, 7] == 1)]
        boxes, edges, chosen = read_graph(path)
        ids = identities(boxes, gt)
        variants = {
            "chosen": chosen,
            "graph": perfect_chains(boxes, ids, lambda a, b: (min(a, b), max(a, b)) in edges),
            "all": perfect_chains(boxes, ids, lambda a, b: True),
        }
        for v, chains in variants.items():
            write(os.path.join(out_dir, v, seq + ".txt"), boxes, chains)


if __name__ == "__main__":
    main()
