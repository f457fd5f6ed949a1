#!/usr/bin/env python3
"""Score the tracker fixtures with py-motmetrics for `tnt eval --protocol motmetrics`.

Usage (from the repository root, py-motmetrics in a throw-away venv; motmetrics 1.4.0 needs
numpy < 2, whose np.asfarray it calls):
    python3 -m venv /tmp/mm && /tmp/mm/bin/pip install "numpy<2" scipy "pandas<2.3" motmetrics==1.4.0
    /tmp/mm/bin/python scripts/reference/motmetrics_expectations.py [--out FILE]

For every tracker fixture (crates/tnt-mot/tests/data/trackers/<tracker>/<SEQ>.txt.gz) and every
sequence of MOT17 train (FRCNN) and PETS09-S2L1, over all frames, this runs exactly what
`python -m motmetrics.apps.eval_motchallenge` runs: ground truth loaded with min_confidence=1,
tracker files with the default -1, `compare_to_groundtruth(gt, ts, 'iou', distth=0.5)`, and
`compute_many(..., generate_overall=True)` with the MOTChallenge metrics plus the counts behind
them. It writes crates/tnt-mot/tests/data/motmetrics_expected.json:

    { "<tracker>": { "<benchmark>": { "<SEQ>" or "OVERALL": { "<metric>": value } } } }

with motmetrics' own metric names; floats in full repr precision, counts as ints. It also writes
crates/tnt-mot/tests/data/motmetrics_tables/<tracker>-<benchmark>.txt: the table that
eval_motchallenge prints for those sequences (`mm.io.render_summary` with the metrics host's
formatters and MOTChallenge names, rows in the sequences' sorted order), byte for byte.
"""

import argparse
import gzip
import io
import json
import os
import sys

import motmetrics as mm

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import BENCHMARKS, FIXTURE_ROOT, TRACKER_FIXTURES, TRACKERS  # noqa: E402

METRICS = list(mm.metrics.motchallenge_metrics) + [
    "num_frames", "num_matches", "num_detections", "num_objects", "num_predictions",
    "idtp", "idfn", "idfp",
]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(FIXTURE_ROOT, "motmetrics_expected.json"))
    ap.add_argument("--tables", default=os.path.join(FIXTURE_ROOT, "motmetrics_tables"))
    a = ap.parse_args()
    out = {}
    mh = mm.metrics.create()
    for tracker in TRACKERS:
        out[tracker] = {}
        for bench, (root, seqs) in BENCHMARKS.items():
            accs = []
            for seq in seqs:
                gt = mm.io.loadtxt(os.path.join(root, seq, "gt", "gt.txt"), fmt="mot15-2D", min_confidence=1)
                with gzip.open(os.path.join(TRACKER_FIXTURES, tracker, seq + ".txt.gz"), "rt") as fp:
                    ts = mm.io.loadtxt(io.StringIO(fp.read()), fmt="mot15-2D")
                accs.append(mm.utils.compare_to_groundtruth(gt, ts, "iou", distth=0.5))
            summary = mh.compute_many(accs, names=seqs, metrics=METRICS, generate_overall=True)
            rows = {}
            for name, row in summary.iterrows():
                vals = {}
                for k in METRICS:
                    v = row[k]
                    vals[k] = int(v) if k.startswith("num_") or k in (
                        "mostly_tracked", "partially_tracked", "mostly_lost", "idtp", "idfn", "idfp") else float(v)
                rows[name] = vals
            out[tracker][bench] = rows
            shown = summary[list(mm.metrics.motchallenge_metrics)]
            table = mm.io.render_summary(shown, formatters=mh.formatters, namemap=mm.io.motchallenge_metric_names)
            os.makedirs(a.tables, exist_ok=True)
            with open(os.path.join(a.tables, "%s-%s.txt" % (tracker, bench)), "w") as fp:
                fp.write(table + "\n")
            print(tracker, bench, "OVERALL idf1 %.4f mota %.4f" % (rows["OVERALL"]["idf1"], rows["OVERALL"]["mota"]))
    with open(a.out, "w") as fp:
        json.dump(out, fp, indent=1, sort_keys=True)
        fp.write("\n")
    print("wrote", a.out)


if __name__ == "__main__":
    main()
