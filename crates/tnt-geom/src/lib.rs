//! `tnt-geom`: camera motion between consecutive frames, for tracklet generation under a moving
//! camera (the paper's §3.1).
//!
//! [`frame`] (grey frames, downscaled) → [`features`] (ORB points off the detection boxes, matched
//! with ratio test and cross-check) → [`ransac`] with [`fundamental`] (normalised eight-point) and
//! [`homography`] (normalised DLT) → [`estimate`] (one [`estimate::PairMotion`] per frame pair:
//! static, homography or epipolar, with degeneracy detection) → [`predict`] (the epipolar box
//! predictor of Eq. 3 and homography box transfer). [`synth`] turns a real sequence into a
//! moving-camera one with a known transform per frame; [`cache`] keeps a sequence's estimates on disk.
#![warn(missing_docs)]
pub mod alternatives;
pub mod cache;
pub mod error;
pub mod estimate;
pub mod features;
pub mod frame;
pub mod fundamental;
pub mod homography;
pub mod predict;
pub mod ransac;
pub mod sequence;
pub mod synth;

pub use error::GeomError;
pub use estimate::{estimate_pair, EstimateOptions, MotionKind, PairMotion};

/// A 3x3 matrix (fundamental matrices, homographies).
pub type Mat3 = nalgebra::Matrix3<f64>;

/// An image point `[x, y]` in full-resolution pixels.
pub type Pt = [f64; 2];

/// `m` applied to the point `p` (homogeneous divide); `None` at infinity.
pub fn apply(m: &Mat3, p: Pt) -> Option<Pt> {
    let w = m[(2, 0)] * p[0] + m[(2, 1)] * p[1] + m[(2, 2)];
    if w.abs() < 1e-12 {
        return None;
    }
    Some([
        (m[(0, 0)] * p[0] + m[(0, 1)] * p[1] + m[(0, 2)]) / w,
        (m[(1, 0)] * p[0] + m[(1, 1)] * p[1] + m[(1, 2)]) / w,
    ])
}

/// Hartley's normalisation of a point set: the similarity taking the centroid to the origin and the
/// mean distance to sqrt(2).
pub fn normaliser(pts: &[Pt]) -> Mat3 {
    let n = pts.len().max(1) as f64;
    let (mut cx, mut cy) = (0.0, 0.0);
    for p in pts {
        cx += p[0];
        cy += p[1];
    }
    cx /= n;
    cy /= n;
    let mut d = 0.0;
    for p in pts {
        d += ((p[0] - cx).powi(2) + (p[1] - cy).powi(2)).sqrt();
    }
    d /= n;
    let s = if d > 1e-12 {
        std::f64::consts::SQRT_2 / d
    } else {
        1.0
    };
    Mat3::new(s, 0.0, -s * cx, 0.0, s, -s * cy, 0.0, 0.0, 1.0)
}

/// `p` under a normaliser from [`normaliser`] (a scale and a shift, no divide).
pub(crate) fn normalised(t: &Mat3, p: Pt) -> Pt {
    [t[(0, 0)] * p[0] + t[(0, 2)], t[(1, 1)] * p[1] + t[(1, 2)]]
}

/// The unit vector minimising `|A x|` for the rows given (the eigenvector of `AᵀA` with the smallest
/// eigenvalue), and that eigenvalue over the largest (how close to a unique solution it is).
pub(crate) fn null_vector9(rows: &[[f64; 9]]) -> ([f64; 9], f64) {
    let mut ata = nalgebra::SMatrix::<f64, 9, 9>::zeros();
    for r in rows {
        for i in 0..9 {
            for j in i..9 {
                ata[(i, j)] += r[i] * r[j];
            }
        }
    }
    for i in 0..9 {
        for j in 0..i {
            ata[(i, j)] = ata[(j, i)];
        }
    }
    let eig = nalgebra::SymmetricEigen::new(ata);
    let (mut k, mut kmax) = (0, 0);
    for i in 1..9 {
        if eig.eigenvalues[i] < eig.eigenvalues[k] {
            k = i;
        }
        if eig.eigenvalues[i] > eig.eigenvalues[kmax] {
            kmax = i;
        }
    }
    let mut v = [0.0; 9];
    for (i, x) in v.iter_mut().enumerate() {
        *x = eig.eigenvectors[(i, k)];
    }
    let ratio = eig.eigenvalues[k].max(0.0) / eig.eigenvalues[kmax].max(1e-300);
    (v, ratio)
}

/// A 3x3 matrix from 9 values in row order.
pub(crate) fn mat_from(v: &[f64; 9]) -> Mat3 {
    Mat3::new(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8])
}
