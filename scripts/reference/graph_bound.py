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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from oracle_linking import filled_rows, identities, load_gt, write_rows  # noqa: E402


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


def chain_rows(boxes, chains):
    """Rows (frame, id, x, y, w, h) of the chains, gaps filled linearly."""
    by_chain = {}
    for cid, chain in enumerate(chains, 1):
        at = by_chain[cid] = {}
        for k in sorted(chain, key=lambda k: boxes[k][0][0]):
            for b in boxes[k]:
                at.setdefault(b[0], np.array(b[1:]))
    return filled_rows(by_chain)


def main():
    graph_dir, gt_root, out_dir = sys.argv[1:4]
    for v in ("chosen", "graph", "all"):
        os.makedirs(os.path.join(out_dir, v), exist_ok=True)
    for path in sorted(glob.glob(os.path.join(graph_dir, "*.txt"))):
        seq = os.path.basename(path)[:-4]
        boxes, edges, chosen = read_graph(path)
        tracks = np.array([(b[0], k, *b[1:]) for k, bs in boxes.items() for b in bs]).reshape(-1, 6)
        ids = identities(tracks, load_gt(gt_root, seq))
        variants = {
            "chosen": chosen,
            "graph": perfect_chains(boxes, ids, lambda a, b: (min(a, b), max(a, b)) in edges),
            "all": perfect_chains(boxes, ids, lambda a, b: True),
        }
        for v, chains in variants.items():
            write_rows(os.path.join(out_dir, v, seq + ".txt"), chain_rows(boxes, chains))


if __name__ == "__main__":
    main()
