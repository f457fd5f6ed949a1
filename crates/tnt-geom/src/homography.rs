//! The homography: normalised direct linear transform from four or more correspondences, and the
//! transfer error. Frames related by a pure camera rotation, a zoom or a dominant plane are related
//! by a homography, which is where the fundamental matrix is ill-posed.

use crate::{apply, mat_from, normalised, normaliser, null_vector9, Mat3, Pt};

/// Whether three points are (nearly) on one line.
fn collinear(a: Pt, b: Pt, c: Pt) -> bool {
    let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    let scale = ((b[0] - a[0]).hypot(b[1] - a[1])) * ((c[0] - a[0]).hypot(c[1] - a[1]));
    cross.abs() <= 1e-3 * scale.max(1e-12)
}

/// H with `p2 ~ H p1` from the correspondences at `idx` (least squares beyond four), scaled so
/// `H[2][2] = 1`; `None` for a degenerate set (collinear minimal sample, or no finite solution).
pub fn dlt(p1: &[Pt], p2: &[Pt], idx: &[usize]) -> Option<Mat3> {
    if idx.len() < 4 {
        return None;
    }
    if idx.len() == 4 {
        let q: Vec<Pt> = idx.iter().map(|&i| p1[i]).collect();
        for s in [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]] {
            if collinear(q[s[0]], q[s[1]], q[s[2]]) {
                return None;
            }
        }
    }
    let a: Vec<Pt> = idx.iter().map(|&i| p1[i]).collect();
    let b: Vec<Pt> = idx.iter().map(|&i| p2[i]).collect();
    let (t1, t2) = (normaliser(&a), normaliser(&b));
    let mut rows = Vec::with_capacity(2 * a.len());
    for (x, y) in a.iter().zip(&b) {
        let [x1, y1] = normalised(&t1, *x);
        let [u, v] = normalised(&t2, *y);
        rows.push([-x1, -y1, -1.0, 0.0, 0.0, 0.0, u * x1, u * y1, u]);
        rows.push([0.0, 0.0, 0.0, -x1, -y1, -1.0, v * x1, v * y1, v]);
    }
    let (v, _) = null_vector9(&rows);
    let hn = mat_from(&v);
    let h = t2.try_inverse()? * hn * t1;
    let s = h[(2, 2)];
    if !s.is_finite() || s.abs() < 1e-12 {
        return None;
    }
    let h = h / s;
    h.iter().all(|x| x.is_finite()).then_some(h)
}

/// Squared transfer error `|p2 - H p1|²` in pixels².
pub fn transfer2(h: &Mat3, p1: Pt, p2: Pt) -> f64 {
    match apply(h, p1) {
        Some(q) => (q[0] - p2[0]).powi(2) + (q[1] - p2[1]).powi(2),
        None => f64::INFINITY,
    }
}

/// The largest displacement `|H c - c|` over the four corners of a `width` x `height` image.
pub fn corner_shift(h: &Mat3, width: f64, height: f64) -> f64 {
    [[0.0, 0.0], [width, 0.0], [0.0, height], [width, height]]
        .iter()
        .map(|&c| transfer2(h, c, c).sqrt())
        .fold(0.0, f64::max)
}
