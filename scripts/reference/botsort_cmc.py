#!/usr/bin/env python3
# usage: botsort_cmc.py SEQ DETFILE FIRST LAST OUT_DIR [--cmc sof|orb|ecc|sift|none] [--config yaml|class] [--score-norm auto|rank|max|none] [--no-images]
#   (throw-away venv, python 3.11: boxmot==25.0.0 installed with --no-deps, plus numpy==2.4.6 opencv-python==4.14.0.94
#    scipy==1.17.1 lapx==0.11.1 rich==15.0.0 PyYAML==6.0.4 torch==2.15.0; torch is imported by boxmot but never
#    runs here: ReID is off)
"""Peer tracker on one MOT sequence with images: boxmot's BoT-SORT with its own camera-motion
compensation (CMC) and appearance (ReID) disabled, restarted at FIRST, results in MOTChallenge form.

SEQ/seqinfo.ini gives imWidth, imHeight, frameRate, imExt, imDir; SEQ/DETFILE is MOT format
(frame,-1,x,y,w,h,score,...). Frames FIRST..LAST are tracked and the ORIGINAL frame numbers are written
to OUT_DIR/<SEQNAME>.txt as frame,id,x,y,w,h,1,-1,-1,-1.

--config yaml (default): boxmot's own BoT-SORT defaults, boxmot/configs/trackers/botsort.yaml (the
  values boxmot's create_tracker/CLI use: track_high 0.63, new_track 0.62, track_buffer 40, match 0.77,
  fuse_first_associate, cmc_method sof, ...). --config class: BotSort.__init__'s keyword defaults
  (track_high 0.5, new_track 0.6, track_buffer 30, match 0.8, cmc_method ecc, ...).
  In both, use_embeddings=False (no ReID) and frame_rate = seqinfo frameRate (BoT-SORT scales
  track_buffer by frame_rate/30). --cmc overrides the config's method; 'none' sets use_cmc=False.
--score-norm auto (default): if the file's max score > 1 (ACF, about -0.5..139) rank-normalise per
  file, the same rule as tnt's score_norm=auto (score -> fraction of the file's scores at or below it,
  computed over the whole file before the frame cut), without tnt's rank_floor; else pass through.
  rank / max (divide by the file max, negatives clipped to 0) / none force one rule.
"""
import argparse, configparser, os, sys, time
import numpy as np
import cv2

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument('seq'); ap.add_argument('det_file'); ap.add_argument('first', type=int); ap.add_argument('last', type=int)
ap.add_argument('out_dir')
ap.add_argument('--cmc', default=None, choices=['sof', 'orb', 'ecc', 'sift', 'none'],
                help="CMC method (default: the config's, sof for --config yaml)")
ap.add_argument('--config', default='yaml', choices=['yaml', 'class'])
ap.add_argument('--score-norm', default='auto', choices=['auto', 'rank', 'max', 'none'])
ap.add_argument('--no-images', action='store_true',
                help='for sequences without frames (MOT17 here): pass a black frame; needs --cmc none')
a = ap.parse_args()
if a.no_images and a.cmc != 'none':
    sys.exit('--no-images needs --cmc none: camera-motion compensation reads the frames')

seq = a.seq.rstrip('/')
name = os.path.basename(seq)
ini = configparser.ConfigParser(); ini.read(os.path.join(seq, 'seqinfo.ini'))
S = ini['Sequence']
W, H = int(S['imWidth']), int(S['imHeight'])
fps = float(S['frameRate'])
im_dir, im_ext = S.get('imDir', 'img1'), S.get('imExt', '.jpg')

d = np.loadtxt(os.path.join(seq, a.det_file), delimiter=',', ndmin=2)
s = d[:, 6].astype(np.float64)
norm = a.score_norm
if norm == 'auto':
    norm = 'rank' if len(s) and s.max() > 1.0 else 'none'
if norm == 'rank':
    srt = np.sort(s)
    s = np.searchsorted(srt, s, side='right') / len(srt)  # fraction of the file's scores <= s; ties stay ties
elif norm == 'max':
    s = np.clip(s, 0.0, None) / max(s.max(), 1e-12)
d[:, 6] = s
d = d[(d[:, 0] >= a.first) & (d[:, 0] <= a.last)]

from boxmot.trackers.box.botsort.tracker import BotSort
from boxmot.trackers.config import load_tracker_config

over = {'use_embeddings': False, 'frame_rate': int(round(fps))}
if a.cmc == 'none':
    over['use_cmc'] = False
elif a.cmc is not None:
    over['use_cmc'] = True; over['cmc_method'] = a.cmc
if a.config == 'yaml':
    kw = load_tracker_config('botsort', None, over)
else:
    kw = over
tracker = BotSort(**kw)
cmc_desc = type(tracker.cmc).__name__ if tracker.cmc is not None else 'off'
print('BotSort config=%s cmc=%s score_norm=%s frame_rate=%d buffer=%d high=%.3f low=%.3f new=%.3f match=%.3f'
      % (a.config, cmc_desc, norm, kw['frame_rate'], tracker.max_time_lost, tracker.track_high_thresh,
         tracker.track_low_thresh, tracker.new_track_thresh, tracker.match_thresh), file=sys.stderr)

blank = np.zeros((H, W, 3), dtype=np.uint8)
rows = []
t0 = time.time()
n = 0
for f in range(a.first, a.last + 1):
    img = blank if a.no_images else cv2.imread(os.path.join(seq, im_dir, '%06d%s' % (f, im_ext)))
    if img is None:
        sys.exit('missing image for frame %d' % f)
    fd = d[d[:, 0] == f]
    dets = np.zeros((len(fd), 6), dtype=np.float32)  # x1,y1,x2,y2,conf,cls(0)
    if len(fd):
        dets[:, 0] = fd[:, 2]; dets[:, 1] = fd[:, 3]
        dets[:, 2] = fd[:, 2] + fd[:, 4]; dets[:, 3] = fd[:, 3] + fd[:, 5]
        dets[:, 4] = fd[:, 6]
    out = tracker.update(dets, img)  # rows: x1,y1,x2,y2,id,conf,cls,det_ind
    for r in out:
        rows.append((f, int(r[4]) + 1, r[0], r[1], r[2] - r[0], r[3] - r[1]))  # boxmot ids start at 0; MOT's at 1
    n += 1
dt = time.time() - t0

os.makedirs(a.out_dir, exist_ok=True)
with open(os.path.join(a.out_dir, name + '.txt'), 'w') as fh:
    for f, i, x, y, w, h in rows:
        fh.write('%d,%d,%.2f,%.2f,%.2f,%.2f,1,-1,-1,-1\n' % (f, i, x, y, w, h))
print('%s: %d frames, %d boxes, %d ids, %.2f s, %.1f frames/s (image reading included, if any)'
      % (name, n, len(rows), len({r[1] for r in rows}), dt, n / dt if dt > 0 else float('inf')))
