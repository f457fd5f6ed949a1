#!/usr/bin/env python3
"""Whole-process TrackEval run on a MOTChallenge layout, for timing (hyperfine / time).

Usage (from the repository root):
    /work/venv-ref/bin/python scripts/reference/trackeval_cli.py \
        --gt-root ../shared/data/MOT17/train \
        --tracker-dir-parent /tmp/te/trackers --trackers iou sort \
        --benchmark MOT17 [--seqs MOT17-02-FRCNN ...] [--json out.json]

    hyperfine -w 1 -r 5 '/work/venv-ref/bin/python scripts/reference/trackeval_cli.py ...'

--gt-root holds <SEQ>/seqinfo.ini and <SEQ>/gt/gt.txt; --tracker-dir-parent holds
<tracker>/<SEQ>.txt (plain text: TrackEval cannot read .gz). Sequences default to every
sub-folder of --gt-root that has gt/gt.txt. The same configuration as make_expectations.py is
used: MotChallenge2DBox, SPLIT_TO_EVAL='train', DO_PREPROC=True, USE_PARALLEL=False, metrics HOTA,
CLEAR, Identity (+ Count), no printing of tables, no output files. Prints one summary line per
tracker (combined HOTA(alpha-mean), MOTA, IDF1); --json writes the COMBINED_SEQ pedestrian values.
--impl motrics runs the same configuration through motrics==0.3.0's drop-in
`motrics.compat.trackeval` (needs /work/venv-motrics, `pip install motrics==0.3.0`; MOT17/16/20
only, motrics refuses BENCHMARK='MOT15'):
    /work/venv-motrics/bin/python scripts/reference/trackeval_cli.py --impl motrics \
        --gt-root ../shared/data/MOT17/train --tracker-dir-parent /tmp/te/trackers \
        --trackers sort --benchmark MOT17
The time includes Python start-up, importing trackeval/numpy/scipy, parsing and all metrics.
"""

import argparse
import json
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gt-root", required=True)
    ap.add_argument("--tracker-dir-parent", required=True)
    ap.add_argument("--trackers", nargs="+", required=True)
    ap.add_argument("--benchmark", default="MOT17", choices=["MOT15", "MOT16", "MOT17", "MOT20"])
    ap.add_argument("--seqs", nargs="+", default=None)
    ap.add_argument("--json", default=None)
    ap.add_argument("--impl", default="trackeval", choices=["trackeval", "motrics"],
                    help="motrics: run motrics.compat.trackeval (use /work/venv-motrics/bin/python)")
    args = ap.parse_args()

    import numpy as np
    from make_expectations import flatten, run_trackeval

    gt_root = os.path.abspath(args.gt_root)
    seqs = args.seqs or sorted(s for s in os.listdir(gt_root)
                               if os.path.isfile(os.path.join(gt_root, s, "gt", "gt.txt")))
    with tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False) as fp:
        fp.write("name\n" + "".join(s + "\n" for s in seqs))
        seqmap = fp.name
    try:
        res = run_trackeval(gt_root, os.path.abspath(args.tracker_dir_parent), seqmap, args.benchmark,
                            args.trackers, impl=args.impl)
    finally:
        os.unlink(seqmap)
    out = {}
    for t in args.trackers:
        c = flatten(res[t]['COMBINED_SEQ']['pedestrian'])
        out[t] = c
        print("%-16s HOTA=%.3f MOTA=%.3f IDF1=%.3f (%d seqs)" % (
            t, 100 * float(np.mean(c['HOTA'])), 100 * c['MOTA'], 100 * c['IDF1'], len(seqs)))
    if args.json:
        with open(args.json, "w") as fp:
            json.dump(out, fp, indent=1)


if __name__ == "__main__":
    main()
