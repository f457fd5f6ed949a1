//! A learned linear edge cost: hand-made pair features ([`edge_features`]) scored by a logistic model
//! that `tnt train --arch linear` fits on the tracker's own labelled graph edges
//! ([`crate::edges`]). Cost = -(w . standardised x + b) = log((1-p)/p).

use serde::{Deserialize, Serialize};

use crate::config::TrackerConfig;
use crate::cost::{pairwise, EdgeScorer};
use crate::error::TrackError;
use crate::graph::{boundary_error, Graph};
use crate::motion::line_fit;
use crate::tracklet::Tracklet;

/// Number of features per edge.
pub const N_FEATURES: usize = 16;

/// Names of the features, in order (for reports and model files).
pub const FEATURE_NAMES: [&str; N_FEATURES] = [
    "gap",
    "err_x",
    "err_y",
    "err",
    "log_h_ratio",
    "log_w_ratio",
    "log_len_first",
    "log_len_second",
    "score_first",
    "score_second",
    "dvel_x",
    "dvel_y",
    "jump_x",
    "jump_y",
    "height",
    "overlap",
];

fn velocity(t: &Tracklet, head: bool, k: usize) -> (f64, f64) {
    let n = t.len().min(k).min(64);
    if n < 2 {
        return (0.0, 0.0);
    }
    let bs = if head {
        &t.boxes[..n]
    } else {
        &t.boxes[t.len() - n..]
    };
    let mut xs = [0.0f64; 64];
    let mut ys = [0.0f64; 64];
    for (i, b) in bs.iter().enumerate() {
        xs[i] = b.x + b.w / 2.0;
        ys[i] = b.y + b.h / 2.0;
    }
    (line_fit(&xs[..n]).2, line_fit(&ys[..n]).2)
}

/// The jitter [`LinearModel::jitter_power`] is measured against: 1.5% of a box height per frame,
/// mid-range for the MOT17 sequences (0.6% to 3.5% on their first halves).
pub const JITTER_REF: f64 = 0.015;

/// How far a sequence's boxes stray from constant velocity: the median, over every three
/// consecutive boxes of a tracklet, of the centre's second difference in box heights (0 when the
/// tracklets hold fewer than 20 such steps). It needs no labels.
pub fn jitter(tracklets: &[Tracklet]) -> f64 {
    let mut r: Vec<f64> = Vec::with_capacity(tracklets.iter().map(|t| t.len()).sum());
    for t in tracklets {
        for w in t.boxes.windows(3) {
            let c = |b: &tnt_mot::BBox| (b.x + b.w / 2.0, b.y + b.h / 2.0);
            let ((x0, y0), (x1, y1), (x2, y2)) = (c(&w[0]), c(&w[1]), c(&w[2]));
            let (dx, dy) = (x2 - 2.0 * x1 + x0, y2 - 2.0 * y1 + y0);
            r.push(dx.hypot(dy) / w[2].h.max(1e-9));
        }
    }
    if r.len() < 20 {
        return 0.0;
    }
    let mid = r.len() / 2;
    *r.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// The factor on the extrapolation errors for a sequence of jitter `jitter` under
/// [`LinearModel::jitter_power`] `power`: (jitter / [`JITTER_REF`])^power, or 1 when either is 0.
pub fn jitter_scale(jitter: f64, power: f64) -> f64 {
    if power == 0.0 || jitter <= 0.0 {
        1.0
    } else {
        (jitter / JITTER_REF).powf(power)
    }
}

/// Features of the pair (`a`, `b` in any order), all scale-free: gap / max_gap, the centre
/// extrapolation errors across the gap (per axis and total, in box sides), |log| height and width
/// ratios, log lengths, mean scores, velocity differences and the raw centre jump (box heights per
/// frame / box sides), box height / image height, and whether the two overlap in time.
pub fn edge_features(
    a: &Tracklet,
    b: &Tracklet,
    cfg: &TrackerConfig,
    image_h: f64,
) -> [f64; N_FEATURES] {
    scaled_edge_features(a, b, cfg, image_h, 1.0)
}

/// [`edge_features`] with the three extrapolation errors multiplied by `error_scale` (see
/// [`LinearModel::error_scale`]).
pub fn scaled_edge_features(
    a: &Tracklet,
    b: &Tracklet,
    cfg: &TrackerConfig,
    image_h: f64,
    error_scale: f64,
) -> [f64; N_FEATURES] {
    let (first, second) = if a.end() <= b.end() { (a, b) } else { (b, a) };
    let p = first.boxes[first.len() - 1];
    let q = second.boxes[0];
    let overlap = second.start <= first.end();
    let (ex, ey, m, gap) = boundary_error(first, second, cfg.gate_fit_frames);
    let v1 = velocity(first, false, cfg.gate_fit_frames);
    let v2 = velocity(second, true, cfg.gate_fit_frames);
    let mm = p.w.min(p.h).min(q.w).min(q.h).max(1e-9);
    let mean = |t: &Tracklet| t.scores.iter().sum::<f64>() / t.len().max(1) as f64;
    let (ex, ey) = (ex / m * error_scale, ey / m * error_scale);
    [
        gap / cfg.max_gap.max(1) as f64,
        ex,
        ey,
        (ex * ex + ey * ey).sqrt(),
        (p.h / q.h).ln().abs(),
        (p.w / q.w).ln().abs(),
        (first.len() as f64).ln(),
        (second.len() as f64).ln(),
        mean(first),
        mean(second),
        (v1.0 / p.h - v2.0 / q.h).abs(),
        (v1.1 / p.h - v2.1 / q.h).abs(),
        ((q.x + q.w / 2.0) - (p.x + p.w / 2.0)).abs() / mm,
        ((q.y + q.h / 2.0) - (p.y + p.h / 2.0)).abs() / mm,
        p.h / image_h.max(1.0),
        f64::from(u8::from(overlap)),
    ]
}

/// A logistic edge model over standardised [`edge_features`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearModel {
    /// Feature means (standardisation).
    pub mean: Vec<f64>,
    /// Feature standard deviations (standardisation).
    pub std: Vec<f64>,
    /// Weights of the standardised features (positive: more likely the same object).
    pub weights: Vec<f64>,
    /// Intercept.
    pub bias: f64,
    /// The extrapolation errors are multiplied by (sequence [`jitter`] / [`JITTER_REF`]) to this
    /// power before standardisation (0, the default: not at all), so that the same error counts
    /// for more where boxes jitter. Set by `tnt train --jitter-power`; the `mot17` preset's model
    /// uses 0.5.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub jitter_power: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl LinearModel {
    /// Logit of "same object" for one feature vector.
    pub fn logit(&self, x: &[f64]) -> f64 {
        debug_assert_eq!(x.len(), self.weights.len());
        let mut z = self.bias;
        for (k, &v) in x.iter().enumerate() {
            z += self.weights[k] * (v - self.mean[k]) / self.std[k];
        }
        z
    }

    /// The factor on the extrapolation errors of a sequence whose tracklets are `tracklets`
    /// (1 when `jitter_power` is 0 or the jitter is unknown).
    pub fn error_scale(&self, tracklets: &[Tracklet]) -> f64 {
        if self.jitter_power == 0.0 {
            return 1.0;
        }
        jitter_scale(jitter(tracklets), self.jitter_power)
    }

    /// Number of features the model reads.
    pub fn len(&self) -> usize {
        self.weights.len()
    }

    /// Whether the model reads no features.
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }

    /// Checks the vectors' lengths (`n` features) and values.
    pub fn validate(&self, n: usize) -> Result<(), TrackError> {
        for (name, v) in [
            ("mean", &self.mean),
            ("std", &self.std),
            ("weights", &self.weights),
        ] {
            if v.len() != n {
                return Err(TrackError::ModelLength {
                    name,
                    found: v.len(),
                    expected: n,
                });
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(TrackError::ModelNonFinite { name });
            }
        }
        if self.std.iter().any(|&s| s <= 0.0)
            || !self.bias.is_finite()
            || !self.jitter_power.is_finite()
        {
            return Err(TrackError::ModelScale);
        }
        Ok(())
    }

    /// Fits by Newton's method (IRLS) with L2 penalty `l2` on the weights; labels 0 = same object.
    /// Samples are weighted so the two classes count equally. Deterministic.
    pub fn fit<const N: usize>(
        x: &[[f64; N]],
        labels: &[u8],
        l2: f64,
    ) -> Result<LinearModel, TrackError> {
        let n = x.len();
        let pos = labels.iter().filter(|&&l| l == 0).count();
        if n == 0 || pos == 0 || pos == n {
            return Err(TrackError::OneClass {
                same: pos,
                total: n,
            });
        }
        let mut mean = vec![0.0; N];
        let mut std = vec![0.0; N];
        for r in x {
            for k in 0..N {
                mean[k] += r[k] / n as f64;
            }
        }
        for r in x {
            for k in 0..N {
                std[k] += (r[k] - mean[k]).powi(2) / n as f64;
            }
        }
        for s in &mut std {
            *s = s.sqrt().max(1e-6);
        }
        let d = N + 1;
        let wpos = n as f64 / (2.0 * pos as f64);
        let wneg = n as f64 / (2.0 * (n - pos) as f64);
        let z: Vec<Vec<f64>> = x
            .iter()
            .map(|r| {
                let mut v = vec![1.0; N + 1];
                for k in 0..N {
                    v[k + 1] = (r[k] - mean[k]) / std[k];
                }
                v
            })
            .collect();
        let mut beta = vec![0.0f64; d];
        for _ in 0..50 {
            let mut g = vec![0.0f64; d];
            let mut h = vec![vec![0.0f64; d]; d];
            for (v, &l) in z.iter().zip(labels) {
                let y = f64::from(u8::from(l == 0));
                let sw = if l == 0 { wpos } else { wneg };
                let e: f64 = v.iter().zip(&beta).map(|(a, b)| a * b).sum();
                let p = 1.0 / (1.0 + (-e).exp());
                let r = sw * (p - y);
                let c = sw * p * (1.0 - p);
                for i in 0..d {
                    g[i] += r * v[i];
                    for j in 0..d {
                        h[i][j] += c * v[i] * v[j];
                    }
                }
            }
            for i in 1..d {
                g[i] += l2 * beta[i];
                h[i][i] += l2;
            }
            h[0][0] += 1e-9;
            let step = solve(h, g).ok_or(TrackError::SingularHessian)?;
            let mut delta: f64 = 0.0;
            for i in 0..d {
                beta[i] -= step[i];
                delta = delta.max(step[i].abs());
            }
            if delta < 1e-9 {
                break;
            }
        }
        Ok(LinearModel {
            mean,
            std,
            weights: beta[1..].to_vec(),
            bias: beta[0],
            jitter_power: 0.0,
        })
    }
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting (small dense systems).
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            if f != 0.0 {
                let (pivot, below) = a.split_at_mut(r);
                for (x, &y) in below[0][c..n].iter_mut().zip(&pivot[c][c..n]) {
                    *x -= f * y;
                }
                b[r] -= f * b[c];
            }
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}

/// Edge costs from a [`LinearModel`].
pub struct LinearCost {
    /// The model.
    pub model: LinearModel,
    /// Tracker settings (gap normaliser and fit length of the features).
    pub cfg: TrackerConfig,
}

impl EdgeScorer for LinearCost {
    fn costs(
        &self,
        tracklets: &[Tracklet],
        graph: &Graph,
        image: (f64, f64),
        _emb: Option<&crate::appearance::Embeddings>,
    ) -> Result<Vec<f64>, TrackError> {
        let scale = self.model.error_scale(tracklets);
        Ok(pairwise(tracklets, graph, |a, b| {
            -self
                .model
                .logit(&scaled_edge_features(a, b, &self.cfg, image.1, scale))
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_separates_a_separable_feature_and_rejects_one_class() {
        let mut x = Vec::new();
        let mut y = Vec::new();
        for i in 0..200 {
            let mut r = [0.0; N_FEATURES];
            r[1] = (i % 10) as f64 * 0.1 + if i % 2 == 0 { 0.0 } else { 2.0 };
            r[4] = (i % 7) as f64;
            x.push(r);
            y.push((i % 2) as u8);
        }
        let m = LinearModel::fit(&x, &y, 1e-3).unwrap();
        m.validate(N_FEATURES).unwrap();
        assert!(
            m.weights[1] < 0.0,
            "a larger error must mean less likely the same: {m:?}"
        );
        let acc = x
            .iter()
            .zip(&y)
            .filter(|(r, &l)| (m.logit(*r) > 0.0) == (l == 0))
            .count();
        assert_eq!(acc, 200);
        assert!(LinearModel::fit(&x, &[0; 200], 1e-3).is_err());
    }

    #[test]
    fn jitter_is_the_median_second_difference_and_scales_the_errors() {
        // Steady motion has no jitter; a box that zig-zags by d has second differences of 4d.
        let steady = crate::tracklet::moving(1, 30, 0.0, 3.0, (0.0, 20.0, 40.0));
        assert_eq!(jitter(std::slice::from_ref(&steady)), 0.0);
        let mut zig = steady.clone();
        for (k, b) in zig.boxes.iter_mut().enumerate() {
            b.x = if k % 2 == 0 { 1.0 } else { -1.0 };
        }
        assert!((jitter(&[zig.clone()]) - 4.0 / 40.0).abs() < 1e-12);
        // Too few steps to tell: unknown (0), and then no scaling.
        let short = crate::tracklet::moving(1, 5, 0.0, 3.0, (0.0, 20.0, 40.0));
        assert_eq!(jitter(&[short]), 0.0);
        assert_eq!(jitter_scale(0.0, 0.5), 1.0);
        assert_eq!(jitter_scale(0.06, 0.0), 1.0);
        assert!((jitter_scale(0.06, 0.5) - 2.0).abs() < 1e-12);
        // The errors (and only they) are scaled; a factor of 1 changes nothing.
        let cfg = TrackerConfig::default();
        let a = crate::tracklet::moving(1, 10, 0.0, 2.0, (0.0, 20.0, 40.0));
        let b = crate::tracklet::moving(16, 10, 40.0, 2.0, (0.0, 20.0, 40.0));
        let plain = edge_features(&a, &b, &cfg, 480.0);
        assert_eq!(scaled_edge_features(&a, &b, &cfg, 480.0, 1.0), plain);
        let doubled = scaled_edge_features(&a, &b, &cfg, 480.0, 2.0);
        for k in 0..N_FEATURES {
            let want = if (1..=3).contains(&k) {
                2.0 * plain[k]
            } else {
                plain[k]
            };
            assert!(
                (doubled[k] - want).abs() < 1e-12,
                "feature {k}: {doubled:?} {plain:?}"
            );
        }
        assert!(plain[3] > 0.0, "the pair has an error to scale: {plain:?}");
        // A model without a jitter power ignores the jitter.
        let mut m = LinearModel {
            mean: vec![0.0; N_FEATURES],
            std: vec![1.0; N_FEATURES],
            weights: vec![0.0; N_FEATURES],
            bias: 0.0,
            jitter_power: 0.0,
        };
        assert_eq!(m.error_scale(&[zig.clone()]), 1.0);
        m.jitter_power = 0.5;
        assert!((m.error_scale(&[zig]) - (0.1f64 / JITTER_REF).sqrt()).abs() < 1e-12);
        m.jitter_power = f64::NAN;
        assert!(m.validate(N_FEATURES).is_err());
    }
}
