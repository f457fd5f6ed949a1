#!/usr/bin/env python3
"""Test oracle for tnt-geom: OpenCV's RANSAC estimators on the same correspondences.

usage: opencv_geometry.py FILE
FILE: first line `F <threshold>` or `H <threshold>`, then one correspondence per line `x1 y1 x2 y2`.
Prints the 9 entries of the matrix (row order): F from cv2.findFundamentalMat(FM_RANSAC,
threshold, 0.999) or H from cv2.findHomography(RANSAC, threshold). Needs opencv-python (a
throw-away venv; never a dependency of tnt).
"""
import sys
import numpy as np
import cv2

lines = open(sys.argv[1]).read().split("\n")
kind, thr = lines[0].split()
thr = float(thr)
pts = np.array([[float(v) for v in l.split()] for l in lines[1:] if l.strip()], dtype=np.float64)
p1, p2 = pts[:, :2].copy(), pts[:, 2:].copy()
cv2.setRNGSeed(0)
if kind == "F":
    m, _ = cv2.findFundamentalMat(p1, p2, cv2.FM_RANSAC, thr, 0.999)
    m = m[:3]
else:
    m, _ = cv2.findHomography(p1, p2, cv2.RANSAC, thr, maxIters=2000, confidence=0.999)
print(" ".join("%.17g" % v for v in m.reshape(-1)))
