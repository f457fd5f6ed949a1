#!/usr/bin/env python3
"""Pure-Python ports of the two numeric kernels a bit-exact TrackEval reimplementation must copy.

Usage (self-test against the installed scipy / numpy, from the repository root):
    /work/venv-ref/bin/python scripts/reference/exact_ports.py

1. `linear_sum_assignment(cost)`: scipy.optimize.linear_sum_assignment (scipy 1.17.1,
   scipy/optimize/rectangular_lsap/rectangular_lsap.cpp: Crouse's shortest augmenting path,
   by PM Larsen). Tie-breaking matters for TrackEval (preprocessing, CLEAR and HOTA all match
   with it), so port it literally: transpose when nc < nr, NO subtraction of the minimum (older
   scipy versions subtracted it; that changes results on ties), `remaining` filled in reverse
   order, the "prefer an unassigned column on equal cost" rule, the dual updates, and for the
   transposed case the output sorted by row (argsort of col4row).
2. `np_sum(values)`: numpy's float64 `np.sum` of a C-contiguous array = 0.0 + pairwise sum over
   the flattened data (blocks of <8 summed sequentially, 8..128 with 8 accumulators, larger
   halves split at n/2 rounded down to a multiple of 8). `a.sum(axis=1)` of a 2-D C array is
   np_sum per row; `a.sum(axis=0)` is a plain sequential sum down each column, EXCEPT when the
   array has a single column (shape (n, 1)), where it is np_sum of that column.

The self-test checks both on thousands of tie-heavy / random inputs and prints the mismatch count
(expected: 0).
"""

import math

INF = math.inf


def linear_sum_assignment(cost):
    """cost: list of rows (nr x nc, floats; minimisation). Returns (row_ind, col_ind) lists."""
    nr = len(cost)
    nc = len(cost[0]) if nr else 0
    if nr == 0 or nc == 0:
        return [], []
    transpose = nc < nr
    if transpose:
        c = [[cost[i][j] for i in range(nr)] for j in range(nc)]
        nr, nc = nc, nr
    else:
        c = [list(r) for r in cost]
    for row in c:
        for x in row:
            if x != x or x == -INF:
                raise ValueError("matrix contains invalid numeric entries")
    u = [0.0] * nr
    v = [0.0] * nc
    path = [-1] * nc
    col4row = [-1] * nr
    row4col = [-1] * nc
    for cur_row in range(nr):
        # augmenting_path()
        min_val = 0.0
        remaining = [nc - it - 1 for it in range(nc)]
        num_remaining = nc
        sr = [False] * nr
        sc = [False] * nc
        spc = [INF] * nc
        i = cur_row
        sink = -1
        while sink == -1:
            index = -1
            lowest = INF
            sr[i] = True
            for it in range(num_remaining):
                j = remaining[it]
                r = min_val + c[i][j] - u[i] - v[j]
                if r < spc[j]:
                    path[j] = i
                    spc[j] = r
                if spc[j] < lowest or (spc[j] == lowest and row4col[j] == -1):
                    lowest = spc[j]
                    index = it
            min_val = lowest
            if min_val == INF:
                raise ValueError("cost matrix is infeasible")
            j = remaining[index]
            if row4col[j] == -1:
                sink = j
            else:
                i = row4col[j]
            sc[j] = True
            num_remaining -= 1
            remaining[index] = remaining[num_remaining]
        # update dual variables
        u[cur_row] += min_val
        for ii in range(nr):
            if sr[ii] and ii != cur_row:
                u[ii] += min_val - spc[col4row[ii]]
        for jj in range(nc):
            if sc[jj]:
                v[jj] -= min_val - spc[jj]
        # augment previous solution
        j = sink
        while True:
            ii = path[j]
            row4col[j] = ii
            col4row[ii], j = j, col4row[ii]
            if ii == cur_row:
                break
    if transpose:
        order = sorted(range(nr), key=lambda k: col4row[k])  # values are distinct
        return [col4row[k] for k in order], order
    return list(range(nr)), col4row


def _pairwise(a, lo, n):
    if n < 8:
        res = 0.0  # numpy: "res = 0.;" then res += a[i] (so -0.0 inputs give +0.0)
        for i in range(lo, lo + n):
            res += a[i]
        return res
    if n <= 128:
        r = [a[lo + k] for k in range(8)]
        i = 8
        while i < n - (n % 8):
            for k in range(8):
                r[k] += a[lo + i + k]
            i += 8
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
        while i < n:
            res += a[lo + i]
            i += 1
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return _pairwise(a, lo, n2) + _pairwise(a, lo + n2, n - n2)


def np_sum(values):
    """numpy float64 np.sum of a contiguous 1-D (or flattened C-contiguous) array."""
    values = list(values)
    return 0.0 + _pairwise(values, 0, len(values))


def _selftest():
    import numpy as np
    from scipy.optimize import linear_sum_assignment as scipy_lsa

    rng = np.random.default_rng(12345)
    bad = 0
    n = 4000
    for _ in range(n):
        g, k = (int(x) for x in rng.integers(1, 10, 2))
        if rng.random() < 0.6:
            m = rng.choice([0.0, 0.0, 0.5, 0.7, 1.0, 0.3000000000000001, 1000.5], size=(g, k))
            m = m * rng.choice([1.0, -1.0])
        else:
            m = rng.random((g, k))
        r1, c1 = scipy_lsa(m)
        r2, c2 = linear_sum_assignment(m.tolist())
        bad += not (list(r1) == r2 and list(c1) == list(c2))
    print("linear_sum_assignment: %d mismatches of %d" % (bad, n))

    bad = 0
    for _ in range(2000):
        size = int(rng.integers(1, 3000))
        a = rng.random(size) * rng.choice([1.0, 1e3, 1e-3])
        bad += float(np.sum(a)) != np_sum(a.tolist())
    for shape in [(500, 3000), (1, 9000), (9000, 1), (37, 41)]:
        a = rng.random(shape)
        bad += float(np.sum(a)) != np_sum(a.ravel().tolist())
    print("np_sum: %d mismatches" % bad)

    bad = 0
    for _ in range(1000):
        g, k = (int(x) for x in rng.integers(1, 60, 2))
        a = rng.random((g, k))
        s1 = a.sum(1)
        s0 = a.sum(0)
        bad += any(float(s1[i]) != np_sum(a[i].tolist()) for i in range(g))
        if k == 1:
            exp0 = [np_sum(a[:, 0].tolist())]
        else:
            exp0 = [0.0] * k
            for i in range(g):
                for j in range(k):
                    exp0[j] += float(a[i, j])
        bad += any(float(s0[j]) != exp0[j] for j in range(k))
    print("axis sums: %d mismatches" % bad)


if __name__ == "__main__":
    _selftest()
