//! The input contract: a batch of pair windows, and a synthetic generator of such batches.

use crate::error::{NnError, Result};
use crate::rng::Rng;

/// A batch of `b` pair windows, row-major f32 buffers.
///
/// `features` is `[b, rows, t]` (rows 0..4 = normalised centre-x, centre-y, w, h; rows 4.. =
/// appearance) and `masks` is `[b, 2, t]` (tracklet 1, tracklet 2). `labels`, when present, holds
/// one class per pair: 0 = same object, 1 = different.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairBatch {
    /// Number of pairs B.
    pub b: usize,
    /// Feature rows per pair, 4 + d.
    pub rows: usize,
    /// Window length T.
    pub t: usize,
    /// `[b, rows, t]` features.
    pub features: Vec<f32>,
    /// `[b, 2, t]` binary masks.
    pub masks: Vec<f32>,
    /// Optional labels, one per pair (0 = same, 1 = different).
    pub labels: Option<Vec<u8>>,
}

impl PairBatch {
    /// An all-zero batch of the given size (no labels).
    pub fn zeros(b: usize, rows: usize, t: usize) -> Self {
        PairBatch {
            b,
            rows,
            t,
            features: vec![0.0; b * rows * t],
            masks: vec![0.0; b * 2 * t],
            labels: None,
        }
    }

    /// Checks buffer lengths and label values.
    pub fn validate(&self) -> Result<()> {
        if self.features.len() != self.b * self.rows * self.t {
            return Err(NnError::Batch(format!(
                "features has {} values, expected b*rows*t = {}*{}*{}",
                self.features.len(),
                self.b,
                self.rows,
                self.t
            )));
        }
        if self.masks.len() != self.b * 2 * self.t {
            return Err(NnError::Batch(format!(
                "masks has {} values, expected b*2*t = {}*2*{}",
                self.masks.len(),
                self.b,
                self.t
            )));
        }
        if let Some(l) = &self.labels {
            if l.len() != self.b {
                return Err(NnError::Batch(format!(
                    "{} labels for {} pairs",
                    l.len(),
                    self.b
                )));
            }
            if let Some(bad) = l.iter().find(|&&v| v > 1) {
                return Err(NnError::Batch(format!("label {bad} is not 0 or 1")));
            }
        }
        Ok(())
    }

    /// Pairs `start..end` as a new batch.
    pub fn slice(&self, start: usize, end: usize) -> PairBatch {
        let (fr, mr) = (self.rows * self.t, 2 * self.t);
        PairBatch {
            b: end - start,
            rows: self.rows,
            t: self.t,
            features: self.features[start * fr..end * fr].to_vec(),
            masks: self.masks[start * mr..end * mr].to_vec(),
            labels: self.labels.as_ref().map(|l| l[start..end].to_vec()),
        }
    }

    /// Synthetic, learnable pairs: half are two pieces of one constant-velocity track (label 0),
    /// half join pieces of two different tracks (label 1), with a linearly interpolated gap and,
    /// for `d > 0`, per-object appearance vectors plus noise. Deterministic for a seed.
    pub fn synthetic(b: usize, d: usize, t: usize, seed: u64) -> PairBatch {
        let rows = 4 + d;
        let mut rng = Rng::new(seed);
        let mut out = PairBatch::zeros(b, rows, t);
        let mut labels = Vec::with_capacity(b);
        for i in 0..b {
            let label = (i % 2) as u8;
            // Object A and (for negatives) object B: start position, velocity, size, embedding.
            let object = |rng: &mut Rng| {
                let x0 = 0.2 + 0.6 * rng.uniform();
                let y0 = 0.3 + 0.4 * rng.uniform();
                let vx = (rng.uniform() - 0.5) * 0.01;
                let vy = (rng.uniform() - 0.5) * 0.004;
                let w = 0.03 + 0.05 * rng.uniform();
                let h = w * (2.0 + rng.uniform());
                let emb: Vec<f64> = (0..d).map(|_| rng.normal()).collect();
                (x0, y0, vx, vy, w, h, emb)
            };
            let a = object(&mut rng);
            let bo = if label == 0 {
                a.clone()
            } else {
                // A different object close to where A is: a jump of 0.04..0.16 in x, 0.02..0.08 in
                // y (random signs) and a size change of 25..60%.
                let mut o = object(&mut rng);
                let sign = |rng: &mut Rng| if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                o.0 = a.0 + sign(&mut rng) * (0.04 + 0.12 * rng.uniform());
                o.1 = a.1 + sign(&mut rng) * (0.02 + 0.06 * rng.uniform());
                let scale = 1.25 + 0.35 * rng.uniform();
                let scale = if rng.uniform() < 0.5 {
                    scale
                } else {
                    1.0 / scale
                };
                o.4 = a.4 * scale;
                o.5 = a.5 * scale;
                o
            };
            let len1 = (4 + rng.below((t / 2).saturating_sub(4))).min(t - 4);
            let gap = rng.below(t / 8 + 1);
            let s2 = (len1 + gap).min(t - 2);
            let e2 = (s2 + 4 + rng.below(t / 2)).min(t);
            let fbase = i * rows * t;
            let mbase = i * 2 * t;
            let put = |out: &mut PairBatch,
                       o: &(f64, f64, f64, f64, f64, f64, Vec<f64>),
                       f: usize,
                       rng: &mut Rng| {
                let tt = f as f64;
                let vals = [o.0 + o.2 * tt, o.1 + o.3 * tt, o.4, o.5];
                for (r, v) in vals.iter().enumerate() {
                    out.features[fbase + r * t + f] = (v + rng.normal() * 0.002) as f32;
                }
                for (r, e) in o.6.iter().enumerate() {
                    out.features[fbase + (4 + r) * t + f] = (e + rng.normal() * 0.3) as f32;
                }
            };
            for f in 0..len1 {
                put(&mut out, &a, f, &mut rng);
                out.masks[mbase + f] = 1.0;
            }
            for f in s2..e2 {
                put(&mut out, &bo, f, &mut rng);
                out.masks[mbase + t + f] = 1.0;
            }
            // Linear interpolation over the gap (mask 0), as the tracker's gap filling does.
            let (t1, t2) = (len1 - 1, s2);
            if t2 > t1 + 1 {
                for r in 0..rows {
                    let v1 = out.features[fbase + r * t + t1];
                    let v2 = out.features[fbase + r * t + t2];
                    for f in t1 + 1..t2 {
                        let a = (f - t1) as f32 / (t2 - t1) as f32;
                        out.features[fbase + r * t + f] = v1 + (v2 - v1) * a;
                    }
                }
            }
            labels.push(label);
        }
        out.labels = Some(labels);
        out
    }
}
