#!/usr/bin/env python3
"""Write TrackEval's own result files for a tracker fixture, for `tnt eval --trackeval-out`.

Usage (from the repository root, with TrackEval in a throw-away venv):
    python3 -m venv /tmp/te && /tmp/te/bin/pip install trackeval==1.3.0 "numpy>=2" scipy
    /tmp/te/bin/python scripts/reference/trackeval_files.py [--benchmark MOT17] [--split all]
        [--tracker sort] [--out crates/tnt-mot/tests/data/trackeval_files/MOT17-all-sort]

Builds the same layout as make_expectations.py (gt and tracker files cropped to the split and
renumbered from 1), runs TrackEval 1.3.0 with OUTPUT_SUMMARY and OUTPUT_DETAILED on, and copies
the two files it writes for class pedestrian, pedestrian_summary.txt and pedestrian_detailed.csv,
into --out unchanged.
"""

import argparse
import contextlib
import io
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import FIXTURE_ROOT  # noqa: E402
from make_expectations import build_layout  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--benchmark", default="MOT17")
    ap.add_argument("--split", default="all")
    ap.add_argument("--tracker", default="sort")
    ap.add_argument("--out")
    a = ap.parse_args()
    out = a.out or os.path.join(FIXTURE_ROOT, "trackeval_files", "%s-%s-%s" % (a.benchmark, a.split, a.tracker))
    import trackeval

    with tempfile.TemporaryDirectory() as tmp:
        build_layout(tmp, a.benchmark, a.split, [a.tracker])
        eval_config = trackeval.Evaluator.get_default_eval_config()
        eval_config.update({
            'USE_PARALLEL': False, 'PRINT_RESULTS': False, 'PRINT_CONFIG': False,
            'TIME_PROGRESS': False, 'OUTPUT_SUMMARY': True, 'OUTPUT_DETAILED': True,
            'PLOT_CURVES': False, 'BREAK_ON_ERROR': True, 'LOG_ON_ERROR': None,
        })
        dataset_config = trackeval.datasets.MotChallenge2DBox.get_default_dataset_config()
        dataset_config.update({
            'GT_FOLDER': os.path.join(tmp, "gt"), 'TRACKERS_FOLDER': os.path.join(tmp, "trackers"),
            'OUTPUT_FOLDER': os.path.join(tmp, "results"), 'TRACKERS_TO_EVAL': [a.tracker],
            'CLASSES_TO_EVAL': ['pedestrian'], 'BENCHMARK': a.benchmark, 'SPLIT_TO_EVAL': 'train',
            'DO_PREPROC': True, 'PRINT_CONFIG': False, 'TRACKER_SUB_FOLDER': '',
            'OUTPUT_SUB_FOLDER': '', 'SKIP_SPLIT_FOL': True,
            'SEQMAP_FILE': os.path.join(tmp, "seqmap.txt"),
            'GT_LOC_FORMAT': '{gt_folder}/{seq}/gt/gt.txt',
        })
        metrics_list = [trackeval.metrics.HOTA(),
                        trackeval.metrics.CLEAR({'THRESHOLD': 0.5, 'PRINT_CONFIG': False}),
                        trackeval.metrics.Identity({'THRESHOLD': 0.5, 'PRINT_CONFIG': False})]
        evaluator = trackeval.Evaluator(eval_config)
        with contextlib.redirect_stdout(io.StringIO()):
            evaluator.evaluate([trackeval.datasets.MotChallenge2DBox(dataset_config)], metrics_list)
        os.makedirs(out, exist_ok=True)
        for name in ("pedestrian_summary.txt", "pedestrian_detailed.csv"):
            shutil.copyfile(os.path.join(tmp, "results", a.tracker, name), os.path.join(out, name))
            print("wrote", os.path.join(out, name))


if __name__ == "__main__":
    main()
