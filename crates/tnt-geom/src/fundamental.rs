//! The fundamental matrix: Hartley's normalised eight-point algorithm with the rank-2 constraint,
//! and the point-to-epipolar-line distances. Convention (OpenCV's and the original code's):
//! `x2ᵀ F x1 = 0`, so the epipolar line in frame 2 of a point `x1` of frame 1 is `l = F x1`.

use crate::{mat_from, normalised, normaliser, null_vector9, Mat3, Pt};

/// F from eight or more correspondences `p1[i] <-> p2[i]` for the indices given (least squares for
/// more than eight), normalised to unit Frobenius norm; `None` for a degenerate set.
pub fn eight_point(p1: &[Pt], p2: &[Pt], idx: &[usize]) -> Option<Mat3> {
    if idx.len() < 8 {
        return None;
    }
    let a: Vec<Pt> = idx.iter().map(|&i| p1[i]).collect();
    let b: Vec<Pt> = idx.iter().map(|&i| p2[i]).collect();
    let (t1, t2) = (normaliser(&a), normaliser(&b));
    let rows: Vec<[f64; 9]> = a
        .iter()
        .zip(&b)
        .map(|(x, y)| {
            let [x1, y1] = normalised(&t1, *x);
            let [x2, y2] = normalised(&t2, *y);
            [x2 * x1, x2 * y1, x2, y2 * x1, y2 * y1, y2, x1, y1, 1.0]
        })
        .collect();
    let (v, _) = null_vector9(&rows);
    let fh = mat_from(&v);
    let svd = fh.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut s = svd.singular_values;
    s[2] = 0.0;
    let f2 = u * Mat3::from_diagonal(&s) * vt;
    let f = t2.transpose() * f2 * t1;
    let n = f.norm();
    if !n.is_finite() || n < 1e-300 {
        return None;
    }
    Some(f / n)
}

/// The epipolar line `F x1` in frame 2, as `(a, b, c)` with `a x + b y + c = 0`.
pub fn line(f: &Mat3, p: Pt) -> [f64; 3] {
    [
        f[(0, 0)] * p[0] + f[(0, 1)] * p[1] + f[(0, 2)],
        f[(1, 0)] * p[0] + f[(1, 1)] * p[1] + f[(1, 2)],
        f[(2, 0)] * p[0] + f[(2, 1)] * p[1] + f[(2, 2)],
    ]
}

/// Squared Sampson distance of a correspondence to `F` (first-order geometric error, pixels²).
pub fn sampson2(f: &Mat3, p1: Pt, p2: Pt) -> f64 {
    let l2 = line(f, p1);
    let l1 = line(&f.transpose(), p2);
    let e = p2[0] * l2[0] + p2[1] * l2[1] + l2[2];
    let d = l2[0] * l2[0] + l2[1] * l2[1] + l1[0] * l1[0] + l1[1] * l1[1];
    if d < 1e-300 {
        f64::INFINITY
    } else {
        e * e / d
    }
}

/// Symmetric epipolar error in pixels: the mean of `x2`'s distance to `F x1` and `x1`'s to `Fᵀ x2`.
pub fn symmetric_error(f: &Mat3, p1: Pt, p2: Pt) -> f64 {
    let l2 = line(f, p1);
    let l1 = line(&f.transpose(), p2);
    let e = (p2[0] * l2[0] + p2[1] * l2[1] + l2[2]).abs();
    let n2 = (l2[0] * l2[0] + l2[1] * l2[1]).sqrt();
    let n1 = (l1[0] * l1[0] + l1[1] * l1[1]).sqrt();
    if n1 < 1e-300 || n2 < 1e-300 {
        return f64::INFINITY;
    }
    0.5 * (e / n2 + e / n1)
}
