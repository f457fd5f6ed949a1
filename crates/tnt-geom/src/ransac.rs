//! RANSAC with MSAC scoring (truncated squared residuals), local optimisation (a least-squares refit
//! on the inliers whenever a better model appears) and the adaptive stopping rule; seeded, so a run
//! is reproducible.

use tnt_mot::rng::Rng;

use crate::{fundamental, homography, Mat3, Pt};

/// Settings of a RANSAC run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RansacOptions {
    /// Inlier threshold on the residual, in pixels.
    pub threshold: f64,
    /// Stop when an all-inlier sample has been drawn with this probability.
    pub confidence: f64,
    /// Most samples drawn.
    pub max_iters: usize,
    /// Seed of the sampler.
    pub seed: u64,
}

impl Default for RansacOptions {
    fn default() -> Self {
        RansacOptions {
            threshold: 1.0,
            confidence: 0.999,
            max_iters: 2000,
            seed: 0,
        }
    }
}

/// A model with a minimal sample size, a fit from any number of correspondences and a residual.
pub trait Model {
    /// Correspondences in a minimal sample.
    const SAMPLE: usize;
    /// The model from the correspondences at `idx` (least squares beyond the minimal size).
    fn fit(p1: &[Pt], p2: &[Pt], idx: &[usize]) -> Option<Mat3>;
    /// The squared residual of one correspondence, pixels².
    fn residual2(m: &Mat3, p1: Pt, p2: Pt) -> f64;
}

/// The fundamental matrix with the Sampson residual.
pub struct Fundamental;

impl Model for Fundamental {
    const SAMPLE: usize = 8;
    fn fit(p1: &[Pt], p2: &[Pt], idx: &[usize]) -> Option<Mat3> {
        fundamental::eight_point(p1, p2, idx)
    }
    fn residual2(m: &Mat3, p1: Pt, p2: Pt) -> f64 {
        fundamental::sampson2(m, p1, p2)
    }
}

/// The homography with the one-sided transfer residual.
pub struct Homography;

impl Model for Homography {
    const SAMPLE: usize = 4;
    fn fit(p1: &[Pt], p2: &[Pt], idx: &[usize]) -> Option<Mat3> {
        homography::dlt(p1, p2, idx)
    }
    fn residual2(m: &Mat3, p1: Pt, p2: Pt) -> f64 {
        homography::transfer2(m, p1, p2)
    }
}

/// The outcome of RANSAC.
#[derive(Debug, Clone)]
pub struct RansacFit {
    /// The model, refitted on its inliers.
    pub model: Mat3,
    /// Which correspondences are inliers.
    pub inliers: Vec<bool>,
    /// How many are.
    pub count: usize,
    /// Samples drawn.
    pub iterations: usize,
}

/// MSAC cost and inlier count of `m`.
fn score<M: Model>(m: &Mat3, p1: &[Pt], p2: &[Pt], t2: f64) -> (f64, usize) {
    let mut cost = 0.0;
    let mut n = 0;
    for (a, b) in p1.iter().zip(p2) {
        let r = M::residual2(m, *a, *b);
        if r < t2 {
            cost += r;
            n += 1;
        } else {
            cost += t2;
        }
    }
    (cost, n)
}

fn inlier_idx<M: Model>(m: &Mat3, p1: &[Pt], p2: &[Pt], t2: f64, out: &mut Vec<usize>) {
    out.clear();
    for (i, (a, b)) in p1.iter().zip(p2).enumerate() {
        if M::residual2(m, *a, *b) < t2 {
            out.push(i);
        }
    }
}

/// Least-squares refits on the inliers while the MSAC cost falls (at most `rounds`).
fn refine<M: Model>(
    mut m: Mat3,
    mut cost: f64,
    p1: &[Pt],
    p2: &[Pt],
    t2: f64,
    rounds: usize,
    idx: &mut Vec<usize>,
) -> (Mat3, f64) {
    for _ in 0..rounds {
        inlier_idx::<M>(&m, p1, p2, t2, idx);
        if idx.len() <= M::SAMPLE {
            break;
        }
        let Some(r) = M::fit(p1, p2, idx) else { break };
        let (c, _) = score::<M>(&r, p1, p2, t2);
        if c < cost {
            m = r;
            cost = c;
        } else {
            break;
        }
    }
    (m, cost)
}

/// Robust estimation of `M` from correspondences `p1[i] <-> p2[i]`; `None` with fewer than a minimal
/// sample or when no sample gives a model.
pub fn ransac<M: Model>(p1: &[Pt], p2: &[Pt], opts: &RansacOptions) -> Option<RansacFit> {
    let n = p1.len().min(p2.len());
    if n < M::SAMPLE {
        return None;
    }
    let (p1, p2) = (&p1[..n], &p2[..n]);
    let t2 = opts.threshold * opts.threshold;
    let mut rng = Rng::new(opts.seed);
    let mut sample = vec![0usize; M::SAMPLE];
    let mut idx = Vec::with_capacity(n);
    let mut best: Option<(Mat3, f64, usize)> = None;
    let mut needed = opts.max_iters;
    let mut it = 0;
    while it < needed.min(opts.max_iters) {
        it += 1;
        let mut k = 0;
        while k < M::SAMPLE {
            let c = rng.below(n);
            if !sample[..k].contains(&c) {
                sample[k] = c;
                k += 1;
            }
        }
        let Some(m) = M::fit(p1, p2, &sample) else {
            continue;
        };
        let (c, _) = score::<M>(&m, p1, p2, t2);
        if best.as_ref().is_none_or(|b| c < b.1) {
            let (m, c) = refine::<M>(m, c, p1, p2, t2, 3, &mut idx);
            let (_, count) = score::<M>(&m, p1, p2, t2);
            best = Some((m, c, count));
            let w = count as f64 / n as f64;
            let denom = (1.0 - w.powi(M::SAMPLE as i32)).max(1e-12).ln();
            if denom < 0.0 {
                let k = ((1.0 - opts.confidence).ln() / denom).ceil();
                needed = if k.is_finite() {
                    k.max(1.0) as usize
                } else {
                    opts.max_iters
                };
            }
        }
    }
    let (m, c, _) = best?;
    let (m, _) = refine::<M>(m, c, p1, p2, t2, 5, &mut idx);
    let inliers: Vec<bool> = p1
        .iter()
        .zip(p2)
        .map(|(a, b)| M::residual2(&m, *a, *b) < t2)
        .collect();
    let count = inliers.iter().filter(|&&x| x).count();
    Some(RansacFit {
        model: m,
        inliers,
        count,
        iterations: it,
    })
}
