#!/usr/bin/env python3
"""Score the tracker fixtures with TrackEval and write the expected values for `tnt eval`.

Usage (from the repository root, after run_trackers.py):
    /work/venv-ref/bin/python scripts/reference/make_expectations.py [--trackers ...] [--out FILE]

Reads crates/tnt-mot/tests/data/trackers/<tracker>/<SEQ>.txt.gz and the gt of
../shared/data/{MOT17,MOT15}/train, and writes crates/tnt-mot/tests/data/trackeval_expected.json:

    { "<tracker>": { "<benchmark>": { "<split>": {
          "sequences": { "<SEQ>": { "<metric>": value, ... }, ... },
          "combined":  { "<metric>": value, ... } } } } }

benchmark: "MOT17" (the 7 MOT17-*-FRCNN train sequences) and "MOT15" (PETS09-S2L1);
split: "all", "first-half" (frames 1..=floor(L/2)), "second-half" (floor(L/2)+1..=L).
For a half, gt and tracker files are both cropped to the half's frames and RENUMBERED from 1
(frame - first_frame + 1) and seqinfo.ini's seqLength is set to the half's length; the tracker
output is the all-frames run cropped (trackers are NOT restarted at the half).

TrackEval 1.3.0 runs as `Evaluator` + `datasets.MotChallenge2DBox` with BENCHMARK=<benchmark>,
SPLIT_TO_EVAL='train', DO_PREPROC=True, USE_PARALLEL=False, no printing, no output files,
metrics HOTA, CLEAR (THRESHOLD 0.5), Identity (THRESHOLD 0.5) and Count (always added by the
Evaluator). "combined" is TrackEval's COMBINED_SEQ for class pedestrian.

Metric values are TrackEval's raw values: ratios are fractions (not x100), HOTA's array fields
(HOTA, DetA, AssA, DetRe, DetPr, AssRe, AssPr, LocA, OWTA, HOTA_TP, HOTA_FN, HOTA_FP) are lists over
the 19 alphas np.arange(0.05, 0.99, 0.05); floats are written with full repr precision, counts
as ints. Count's per-sequence entry also has 'Frames' (TrackEval's Count.eval_sequence returns it,
combine_sequences drops it).
"""

import argparse
import contextlib
import io
import json
import os
import shutil
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import (BENCHMARKS, EXPECTED_JSON, SPLITS, TRACKER_FIXTURES, TRACKERS,  # noqa: E402
                     read_csv_rows, read_seqinfo)

HOTA_FLOAT_ARRAYS = ['HOTA', 'DetA', 'AssA', 'DetRe', 'DetPr', 'AssRe', 'AssPr', 'LocA', 'OWTA']
HOTA_INT_ARRAYS = ['HOTA_TP', 'HOTA_FN', 'HOTA_FP']
HOTA_FLOATS = ['HOTA(0)', 'LocA(0)', 'HOTALocA(0)']
CLEAR_FLOATS = ['MOTA', 'MOTP', 'MODA', 'CLR_Re', 'CLR_Pr', 'MTR', 'PTR', 'MLR', 'sMOTA',
                'CLR_F1', 'FP_per_frame', 'MOTAL', 'MOTP_sum']
CLEAR_INTS = ['CLR_TP', 'CLR_FN', 'CLR_FP', 'IDSW', 'MT', 'PT', 'ML', 'Frag', 'CLR_Frames']
ID_FLOATS = ['IDF1', 'IDR', 'IDP']
ID_INTS = ['IDTP', 'IDFN', 'IDFP']
COUNT_INTS = ['Dets', 'GT_Dets', 'IDs', 'GT_IDs', 'Frames']

FLOAT_FIELDS = set(HOTA_FLOATS + CLEAR_FLOATS + ID_FLOATS)
INT_FIELDS = set(CLEAR_INTS + ID_INTS + COUNT_INTS)


def split_range(split, seq_length):
    """Inclusive 1-based frame range of a split."""
    half = seq_length // 2
    if split == "all":
        return 1, seq_length
    if split == "first-half":
        return 1, half
    if split == "second-half":
        return half + 1, seq_length
    raise ValueError(split)


def crop_lines(rows, lo, hi):
    """Keep rows with lo <= frame <= hi, renumber frame -> frame - lo + 1; rows are string lists."""
    out = []
    for r in rows:
        f = int(float(r[0]))
        if lo <= f <= hi:
            out.append(",".join([str(f - lo + 1)] + r[1:]) + "\n")
    return "".join(out)


def write_seqinfo(path, info, seq_length):
    with open(path, "w") as fp:
        fp.write("[Sequence]\n")
        for k, v in info.items():
            fp.write("%s=%s\n" % (k, seq_length if k == "seqLength" else v))


def build_layout(tmp, benchmark, split, trackers):
    """Create tmp/gt/<SEQ>/{seqinfo.ini,gt/gt.txt}, tmp/trackers/<t>/<SEQ>.txt, tmp/seqmap.txt."""
    root, seqs = BENCHMARKS[benchmark]
    for seq in seqs:
        info = read_seqinfo(os.path.join(root, seq))
        lo, hi = split_range(split, int(info["seqLength"]))
        gt_dir = os.path.join(tmp, "gt", seq, "gt")
        os.makedirs(gt_dir)
        write_seqinfo(os.path.join(tmp, "gt", seq, "seqinfo.ini"), info, hi - lo + 1)
        with open(os.path.join(gt_dir, "gt.txt"), "w") as fp:
            fp.write(crop_lines(read_csv_rows(os.path.join(root, seq, "gt", "gt.txt")), lo, hi))
        for tracker in trackers:
            tdir = os.path.join(tmp, "trackers", tracker)
            os.makedirs(tdir, exist_ok=True)
            src = os.path.join(TRACKER_FIXTURES, tracker, seq + ".txt.gz")
            with open(os.path.join(tdir, seq + ".txt"), "w") as fp:
                fp.write(crop_lines(read_csv_rows(src), lo, hi))
    with open(os.path.join(tmp, "seqmap.txt"), "w") as fp:
        fp.write("name\n" + "".join(s + "\n" for s in seqs))


def run_trackeval(gt_folder, trackers_folder, seqmap_file, benchmark, trackers, quiet=True, impl="trackeval"):
    """Run TrackEval exactly as the reference does; returns output_res['MotChallenge2DBox'].

    impl="motrics" runs the same configuration through motrics' drop-in
    `motrics.compat.trackeval` (PyPI motrics==0.3.0, Rust core) instead, for timing/cross-checks.
    """
    if impl == "trackeval":
        import trackeval
    elif impl == "motrics":
        import motrics.compat.trackeval as trackeval
    else:
        raise ValueError(impl)
    eval_config = trackeval.Evaluator.get_default_eval_config()
    eval_config.update({
        'USE_PARALLEL': False, 'PRINT_RESULTS': False, 'PRINT_CONFIG': False,
        'TIME_PROGRESS': False, 'OUTPUT_SUMMARY': False, 'OUTPUT_DETAILED': False,
        'PLOT_CURVES': False, 'OUTPUT_EMPTY_CLASSES': False, 'LOG_ON_ERROR': None,
        'BREAK_ON_ERROR': True,
    })
    dataset_config = trackeval.datasets.MotChallenge2DBox.get_default_dataset_config()
    dataset_config.update({
        'GT_FOLDER': gt_folder, 'TRACKERS_FOLDER': trackers_folder, 'OUTPUT_FOLDER': None,
        'TRACKERS_TO_EVAL': list(trackers), 'CLASSES_TO_EVAL': ['pedestrian'],
        'BENCHMARK': benchmark, 'SPLIT_TO_EVAL': 'train', 'DO_PREPROC': True,
        'PRINT_CONFIG': False, 'TRACKER_SUB_FOLDER': '', 'SKIP_SPLIT_FOL': True,
        'SEQMAP_FILE': seqmap_file, 'GT_LOC_FORMAT': '{gt_folder}/{seq}/gt/gt.txt',
    })
    metrics_list = [trackeval.metrics.HOTA(),
                    trackeval.metrics.CLEAR({'THRESHOLD': 0.5, 'PRINT_CONFIG': False}),
                    trackeval.metrics.Identity({'THRESHOLD': 0.5, 'PRINT_CONFIG': False})]
    evaluator = trackeval.Evaluator(eval_config)
    dataset_list = [trackeval.datasets.MotChallenge2DBox(dataset_config)]
    sink = io.StringIO()
    with contextlib.redirect_stdout(sink) if quiet else contextlib.nullcontext():
        output_res, output_msg = evaluator.evaluate(dataset_list, metrics_list)
    for t in trackers:
        if output_msg['MotChallenge2DBox'][t] != 'Success':
            raise RuntimeError("TrackEval failed on %s: %s" % (t, output_msg['MotChallenge2DBox'][t]))
    return output_res['MotChallenge2DBox']


def to_json_value(field, v):
    if field in HOTA_INT_ARRAYS:
        arr = np.asarray(v)
        assert np.all(arr == np.round(arr)), field
        return [int(x) for x in arr]
    if field in HOTA_FLOAT_ARRAYS:
        return [float(x) for x in np.asarray(v)]
    if field in FLOAT_FIELDS:
        return float(v)
    if field in INT_FIELDS:
        assert float(v) == int(v), (field, v)
        return int(v)
    raise KeyError(field)


def flatten(metric_res):
    """{metric_name: {field: value}} -> {field: json value}, in TrackEval's field order."""
    out = {}
    for metric in ('HOTA', 'CLEAR', 'Identity', 'Count'):
        for field, v in metric_res[metric].items():
            assert field not in out, field
            out[field] = to_json_value(field, v)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trackers", nargs="+", default=TRACKERS)
    ap.add_argument("--out", default=EXPECTED_JSON)
    args = ap.parse_args()

    result = {t: {} for t in args.trackers}
    for benchmark, (_root, seqs) in BENCHMARKS.items():
        for split in SPLITS:
            tmp = tempfile.mkdtemp(prefix="tnt-trackeval-")
            try:
                build_layout(tmp, benchmark, split, args.trackers)
                res = run_trackeval(os.path.join(tmp, "gt"), os.path.join(tmp, "trackers"),
                                    os.path.join(tmp, "seqmap.txt"), benchmark, args.trackers)
            finally:
                shutil.rmtree(tmp)
            for t in args.trackers:
                r = res[t]
                entry = {
                    "sequences": {seq: flatten(r[seq]['pedestrian']) for seq in seqs},
                    "combined": flatten(r['COMBINED_SEQ']['pedestrian']),
                }
                result[t].setdefault(benchmark, {})[split] = entry
                c = entry["combined"]
                print("%-10s %-6s %-12s HOTA(0)=%.4f mean HOTA=%.4f MOTA=%.4f IDF1=%.4f IDSW=%d Frag=%d" % (
                    t, benchmark, split, c['HOTA(0)'], float(np.mean(c['HOTA'])), c['MOTA'], c['IDF1'],
                    c['IDSW'], c['Frag']), flush=True)

    with open(args.out, "w") as fp:
        json.dump(result, fp, indent=1)
        fp.write("\n")
    print("wrote %s (%d bytes)" % (args.out, os.path.getsize(args.out)))


if __name__ == "__main__":
    main()
