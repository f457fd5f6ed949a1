#!/usr/bin/env python3
# usage: peers_pets.py SEQ DETFILE FIRST LAST OUT_ROOT FPS   (throw-away venv: numpy scipy cjm-byte-track==0.0.6 sort-track==0.0.8)
"""Peer trackers on one MOT sequence half: cjm ByteTrack and original SORT, restarted at the half's first frame."""
import sys, os, numpy as np
seq, det_file, first, last, out_root, fps = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5], float(sys.argv[6])
name = os.path.basename(seq.rstrip('/'))
d = np.loadtxt(os.path.join(seq, det_file), delimiter=',')
d = d[(d[:, 0] >= first) & (d[:, 0] <= last)]
import configparser
ini = configparser.ConfigParser(); ini.read(os.path.join(seq, 'seqinfo.ini'))
H, W = int(ini['Sequence']['imHeight']), int(ini['Sequence']['imWidth'])
from cjm_byte_track.core import BYTETracker
from sort.tracker import SortTracker
def run(tracker_name, make):
    t = make(); rows = []
    for f in range(first, last + 1):
        fd = d[d[:, 0] == f]
        dets = np.zeros((len(fd), 5))
        if len(fd):
            dets[:, 0] = fd[:, 2]; dets[:, 1] = fd[:, 3]; dets[:, 2] = fd[:, 2] + fd[:, 4]; dets[:, 3] = fd[:, 3] + fd[:, 5]; dets[:, 4] = fd[:, 6]
        if tracker_name == 'bytetrack':
            for s in t.update(dets, (H, W), (H, W)):
                x, y, w, h = s.tlwh
                rows.append((f, s.track_id, x, y, w, h))
        else:
            d6 = np.concatenate([dets, np.zeros((len(dets), 1))], axis=1)
            res = t.update(d6 if len(d6) else np.empty((0, 6)), None)
            for r in res:
                rows.append((f, int(r[4]), r[0], r[1], r[2] - r[0], r[3] - r[1]))
    od = os.path.join(out_root, tracker_name); os.makedirs(od, exist_ok=True)
    with open(os.path.join(od, name + '.txt'), 'w') as fh:
        for f, i, x, y, w, h in rows:
            fh.write('%d,%d,%.2f,%.2f,%.2f,%.2f,1,-1,-1,-1\n' % (f, i, x, y, w, h))
import time
for nm, mk in [('bytetrack', lambda: BYTETracker(track_thresh=0.6, track_buffer=30, match_thresh=0.9, frame_rate=fps)),
               ('sort', lambda: SortTracker())]:
    t0 = time.time(); run(nm, mk); print(nm, '%.2f s' % (time.time() - t0))
