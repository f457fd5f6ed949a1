"""Shared helpers for the reference-fixture generators in scripts/reference/.

Not product code: these scripts produce test fixtures (tracker outputs and
TrackEval expectations) that the Rust evaluator `tnt eval` is checked against.

Run the scripts with the throw-away virtualenv, from the repository root, e.g.
    /work/venv-ref/bin/python scripts/reference/run_trackers.py
"""

import configparser
import gzip
import io
import os

# Repository root (this file lives in <root>/scripts/reference/).
REPO_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))

# Shared benchmark data (never copied into the repo).
DATA_ROOT = os.environ.get("TNT_DATA", os.path.abspath(os.path.join(REPO_ROOT, "..", "shared", "data")))

# Where the fixtures go.
FIXTURE_ROOT = os.path.join(REPO_ROOT, "crates", "tnt-mot", "tests", "data")
TRACKER_FIXTURES = os.path.join(FIXTURE_ROOT, "trackers")
EXPECTED_JSON = os.path.join(FIXTURE_ROOT, "trackeval_expected.json")

MOT17_SEQS = ["MOT17-%02d-FRCNN" % n for n in (2, 4, 5, 9, 10, 11, 13)]
MOT15_SEQS = ["PETS09-S2L1"]

# benchmark name -> (train folder, sequences)
BENCHMARKS = {
    "MOT17": (os.path.join(DATA_ROOT, "MOT17", "train"), MOT17_SEQS),
    "MOT15": (os.path.join(DATA_ROOT, "MOT15", "train"), MOT15_SEQS),
}

TRACKERS = ["iou", "sort", "bytetrack", "gt", "noisy"]
SPLITS = ["all", "first-half", "second-half"]


def seq_dir(benchmark, seq):
    return os.path.join(BENCHMARKS[benchmark][0], seq)


def split_frames(seq_length, split):
    """The 1-based frame range (first, last) of a split in SPLITS (halves as in tnt: floor(L/2))."""
    h = seq_length // 2
    return {"all": (1, seq_length), "first-half": (1, h), "second-half": (h + 1, seq_length)}[split]


def read_seqinfo(path_to_seq_dir):
    """Return the [Sequence] section of seqinfo.ini as a dict of strings."""
    ini = configparser.ConfigParser()
    ini.optionxform = str  # keep key case (seqLength, frameRate, ...)
    ini.read(os.path.join(path_to_seq_dir, "seqinfo.ini"))
    return dict(ini["Sequence"])


def read_csv_rows(path):
    """Read a MOTChallenge text file into a list of lists of strings (no parsing)."""
    opener = gzip.open if path.endswith(".gz") else open
    rows = []
    with opener(path, "rt") as fp:
        for line in fp:
            line = line.strip()
            if not line:
                continue
            rows.append([c.strip() for c in line.split(",")])
    return rows


def fmt_num(v, decimals=2):
    """Format a float with at most `decimals` decimals, no trailing zeros, no '-0'."""
    s = "%.*f" % (decimals, v)
    if "." in s:
        s = s.rstrip("0").rstrip(".")
    if s in ("-0", ""):
        s = "0"
    return s


def write_gz_text(path, text):
    """Write `text` gzip-compressed, deterministically (mtime=0, no file name)."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as raw:
        with gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0, compresslevel=9) as gz:
            gz.write(text.encode("ascii"))


def result_lines(rows):
    """rows: iterable of (frame:int, id:int, x, y, w, h, conf) -> sorted 10-column MOT lines.

    Coordinates and confidence are rounded to 2 decimals; rows are sorted by (frame, id).
    Either floats or preformatted strings are accepted for the numeric columns.
    """
    out = []
    for frame, tid, x, y, w, h, conf in sorted(rows, key=lambda r: (r[0], r[1])):
        vals = [v if isinstance(v, str) else fmt_num(v) for v in (x, y, w, h, conf)]
        out.append("%d,%d,%s,%s,%s,%s,%s,-1,-1,-1\n" % (frame, tid, *vals))
    return "".join(out)


def validate_rows(rows, seq_length, what):
    """Assert the fixture invariants: w>0, h>0, 1<=frame<=seqLength, unique id per frame."""
    seen = set()
    for frame, tid, x, y, w, h, _conf in rows:
        wf, hf = float(w), float(h)
        assert 1 <= frame <= seq_length, "%s: frame %d out of 1..=%d" % (what, frame, seq_length)
        assert wf > 0 and hf > 0, "%s: non-positive box at frame %d id %d" % (what, frame, tid)
        assert (frame, tid) not in seen, "%s: duplicated id %d in frame %d" % (what, tid, frame)
        seen.add((frame, tid))
