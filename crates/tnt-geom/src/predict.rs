//! Box prediction under camera motion: homography transfer of a box, and the paper's epipolar
//! predictor (Eq. 3) solved in closed form.
//!
//! The epipolar predictor finds the box `(u, v, w, h)` at t+1 whose four corners lie as close as
//! possible to the epipolar lines `F c_i` of the four corners `c_i` at t, measured as geometric
//! point-to-line distances in pixels (the original code used unnormalised algebraic residuals), with
//! the paper's soft size term (`w, h` near the reference size) and a weak prior toward a reference
//! box (the homography-transferred, velocity-extrapolated box): along the epipolar lines the corner
//! term alone leaves the box free, and the prior fixes it there.

use nalgebra::{Matrix4, Vector4};
use tnt_mot::BBox;

use crate::fundamental::line;
use crate::{apply, Mat3};

/// The box `b` carried by the homography `h`: centre mapped, width and height from the mapped edges.
pub fn transfer_box(h: &Mat3, b: &BBox) -> BBox {
    let c = [
        [b.x, b.y],
        [b.x + b.w, b.y],
        [b.x, b.y + b.h],
        [b.x + b.w, b.y + b.h],
    ];
    let mut q = [[0.0; 2]; 4];
    for (o, p) in q.iter_mut().zip(&c) {
        match apply(h, *p) {
            Some(v) => *o = v,
            None => return *b,
        }
    }
    let Some(m) = apply(h, [b.x + b.w / 2.0, b.y + b.h / 2.0]) else {
        return *b;
    };
    let w = (0.5 * ((q[1][0] - q[0][0]) + (q[3][0] - q[2][0]))).max(1.0);
    let hh = (0.5 * ((q[2][1] - q[0][1]) + (q[3][1] - q[1][1]))).max(1.0);
    BBox::new(m[0] - w / 2.0, m[1] - hh / 2.0, w, hh)
}

/// Weights of the epipolar predictor's terms (the corner-to-line term has weight 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpipolarOptions {
    /// Weight of the size term `(w - w_ref, h - h_ref)`.
    pub size_weight: f64,
    /// Weight of the centre prior toward the reference box.
    pub prior_weight: f64,
}

impl Default for EpipolarOptions {
    fn default() -> Self {
        EpipolarOptions {
            size_weight: 0.3,
            prior_weight: 0.1,
        }
    }
}

/// The box at t+1 from the box `from` at t and the fundamental matrix `f` (`x_{t+1}ᵀ F x_t = 0`),
/// regularised toward `prior` (its size and centre); `prior` itself if the system is singular.
pub fn epipolar_box(f: &Mat3, from: &BBox, prior: &BBox, opts: &EpipolarOptions) -> BBox {
    // Unknowns z = (u, v, w, h); corner k = (u + ax_k w, v + ay_k h).
    let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)];
    let mut ata = Matrix4::<f64>::zeros();
    let mut atb = Vector4::<f64>::zeros();
    let mut add = |row: [f64; 4], rhs: f64| {
        let r = Vector4::from(row);
        ata += r * r.transpose();
        atb += r * rhs;
    };
    for &(ax, ay) in &corners {
        let l = line(f, [from.x + ax * from.w, from.y + ay * from.h]);
        let n = l[0].hypot(l[1]);
        if n < 1e-12 {
            continue;
        }
        let (a, b, c) = (l[0] / n, l[1] / n, l[2] / n);
        add([a, b, a * ax, b * ay], -c);
    }
    let s = opts.size_weight;
    add([0.0, 0.0, s, 0.0], s * prior.w);
    add([0.0, 0.0, 0.0, s], s * prior.h);
    let p = opts.prior_weight;
    add([p, 0.0, p / 2.0, 0.0], p * (prior.x + prior.w / 2.0));
    add([0.0, p, 0.0, p / 2.0], p * (prior.y + prior.h / 2.0));
    match ata.cholesky() {
        Some(ch) => {
            let z = ch.solve(&atb);
            if z.iter().all(|v| v.is_finite()) {
                BBox::new(z[0], z[1], z[2].max(1.0), z[3].max(1.0))
            } else {
                *prior
            }
        }
        None => *prior,
    }
}
