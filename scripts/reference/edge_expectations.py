#!/usr/bin/env python3
"""TrackEval 1.3.0 expectations for the hand-made edge-case sequences in crates/tnt-mot/tests/data/edge.

Run from the repository root:
    /work/venv-ref/bin/python scripts/reference/edge_expectations.py
Writes crates/tnt-mot/tests/data/edge/expected.json (per-sequence and COMBINED_SEQ pedestrian values).
"""
import json
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_expectations import flatten, run_trackeval  # noqa: E402

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "crates", "tnt-mot", "tests", "data", "edge")
seqs = sorted(os.listdir(os.path.join(root, "gt")))
with tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False) as fp:
    fp.write("name\n" + "".join(s + "\n" for s in seqs))
res = run_trackeval(os.path.join(root, "gt"), os.path.join(root, "trk"), fp.name, "MOT17", ["edge"])
os.unlink(fp.name)
out = {"sequences": {s: flatten(res["edge"][s]["pedestrian"]) for s in seqs},
       "combined": flatten(res["edge"]["COMBINED_SEQ"]["pedestrian"])}
with open(os.path.join(root, "expected.json"), "w") as f:
    json.dump(out, f, indent=1)
print("wrote", os.path.join(root, "expected.json"))
