//! How far a score could move on other footage like it: intervals for the metrics by a paired
//! bootstrap. Each sequence's scored frames are cut into blocks that are scored on their own
//! ([`crate::EvalOptions::block_frames`]); a resample redraws, within every sequence, as many
//! blocks as it has, with replacement ([`Unit::Blocks`]), or redraws whole sequences
//! ([`Unit::Sequences`]), and combines what it drew as TrackEval combines sequences. Every tracker
//! is redrawn with the same draws, so differences between trackers are paired.
//!
//! A block is scored alone, so identities are cut at its borders: block intervals measure how the
//! scores vary from one stretch of footage to another, with the tracker's decisions held fixed.
//! The point values themselves always come from the whole selection.

use rayon::prelude::*;

use crate::error::{MotError, Result};
use crate::metrics::Metrics;
use crate::rng::Rng;

/// One metric read from combined metrics (e.g. IDF1 as a fraction).
pub type MetricFn = fn(&Metrics) -> f64;

/// A two-sided interval `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// Whether `x` lies inside (ends included).
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
}

/// What a resample redraws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Unit {
    /// Blocks, within each sequence (as many as it has): how much a score depends on which
    /// stretches of footage were scored, with the tracker's decisions held fixed.
    #[default]
    Blocks,
    /// Whole sequences (as many as there are), each with all its blocks: each sequence's share
    /// of a difference counts as one draw, so a difference that sits in a few sequences gets a
    /// wide interval (coarse with few sequences).
    Sequences,
}

/// How a bootstrap is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BootstrapOptions {
    /// What a resample redraws.
    pub unit: Unit,
    /// Number of resamples.
    pub resamples: usize,
    /// Seed of the draws (the same seed gives the same intervals).
    pub seed: u64,
    /// Coverage of the intervals, in (0, 1), e.g. 0.95.
    pub level: f64,
}

/// One tracker's intervals, per metric: for its value, and for its difference from the first
/// tracker (the reference; its own differences are `[0, 0]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Spread {
    /// Interval of the value, per metric.
    pub value: Vec<Interval>,
    /// Interval of the value minus the reference tracker's, per metric.
    pub diff: Vec<Interval>,
    /// Per metric, the share of resamples in which the difference from the reference, placed as
    /// its interval is, is above zero (the reference itself: 0).
    pub above: Vec<f64>,
}

/// The intervals of `metrics` for every tracker. `blocks[t][s]` holds tracker `t`'s block metrics
/// of sequence `s` (cut the same way for every tracker) and `point[t][m]` the value of metric
/// `m` on the whole selection, around which its interval is placed: the interval is the point
/// plus the `level` quantiles of (resampled value - all-blocks value).
pub fn paired(
    blocks: &[Vec<Vec<Metrics>>],
    point: &[Vec<f64>],
    metrics: &[MetricFn],
    opts: &BootstrapOptions,
) -> Result<Vec<Spread>> {
    if opts.resamples == 0 || !(opts.level > 0.0 && opts.level < 1.0) {
        return Err(MotError::Invalid(format!(
            "bootstrap: expected at least 1 resample and a level in (0, 1), found {} and {}",
            opts.resamples, opts.level
        )));
    }
    let Some(first) = blocks.first() else {
        return Ok(Vec::new());
    };
    let shape: Vec<usize> = first.iter().map(Vec::len).collect();
    if blocks
        .iter()
        .any(|t| t.iter().map(Vec::len).collect::<Vec<_>>() != shape)
        || point.len() != blocks.len()
        || point.iter().any(|p| p.len() != metrics.len())
        || shape.contains(&0)
    {
        return Err(MotError::Invalid(
            "bootstrap: every tracker needs the same blocks of every sequence, and a point value \
             per metric"
                .into(),
        ));
    }
    // The metrics of tracker `t` over the chosen (sequence, block) pairs, combined.
    let eval = |t: usize, chosen: &[(usize, usize)]| -> Vec<f64> {
        let picked: Vec<&Metrics> = chosen.iter().map(|&(s, b)| &blocks[t][s][b]).collect();
        let m = Metrics::combine_refs(&picked);
        metrics.iter().map(|f| f(&m)).collect()
    };
    let every: Vec<(usize, usize)> = shape
        .iter()
        .enumerate()
        .flat_map(|(s, &n)| (0..n).map(move |b| (s, b)))
        .collect();
    let all: Vec<Vec<f64>> = (0..blocks.len()).map(|t| eval(t, &every)).collect();
    // Per resample, per tracker, per metric: the resampled value.
    let draws: Vec<Vec<Vec<f64>>> = (0..opts.resamples)
        .into_par_iter()
        .map(|r| {
            let mut rng = Rng::new(
                opts.seed
                    .wrapping_mul(0x2545_F491_4F6C_DD1D)
                    .wrapping_add(r as u64),
            );
            let chosen: Vec<(usize, usize)> = match opts.unit {
                Unit::Blocks => shape
                    .iter()
                    .enumerate()
                    .flat_map(|(s, &n)| (0..n).map(move |_| s))
                    .map(|s| (s, rng.below(shape[s])))
                    .collect(),
                Unit::Sequences => (0..shape.len())
                    .map(|_| rng.below(shape.len()))
                    .flat_map(|s| (0..shape[s]).map(move |b| (s, b)))
                    .collect(),
            };
            (0..blocks.len()).map(|t| eval(t, &chosen)).collect()
        })
        .collect();
    let tail = (1.0 - opts.level) / 2.0;
    let around = |p: f64, mut dev: Vec<f64>| -> Interval {
        dev.sort_by(f64::total_cmp);
        Interval {
            lo: p + quantile(&dev, tail),
            hi: p + quantile(&dev, 1.0 - tail),
        }
    };
    Ok((0..blocks.len())
        .map(|t| {
            let mut spread = Spread {
                value: Vec::new(),
                diff: Vec::new(),
                above: Vec::new(),
            };
            for m in 0..metrics.len() {
                let dev = draws.iter().map(|d| d[t][m] - all[t][m]).collect();
                spread.value.push(around(point[t][m], dev));
                let (centre, at) = (all[t][m] - all[0][m], point[t][m] - point[0][m]);
                let dev: Vec<f64> = draws.iter().map(|d| d[t][m] - d[0][m] - centre).collect();
                spread.above.push(if t == 0 {
                    0.0
                } else {
                    dev.iter().filter(|&&x| at + x > 0.0).count() as f64 / dev.len() as f64
                });
                spread.diff.push(around(at, dev));
            }
            spread
        })
        .collect())
}

/// The `q` quantile of sorted `v` by linear interpolation between order statistics (NumPy's
/// default).
fn quantile(v: &[f64], q: f64) -> f64 {
    let pos = q * (v.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos - pos.floor());
    match v.get(i + 1) {
        Some(next) => v[i] + frac * (next - v[i]),
        None => v[i],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_as_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 4.0);
        assert!((quantile(&v, 0.5) - 2.5).abs() < 1e-12);
        assert!((quantile(&v, 0.25) - 1.75).abs() < 1e-12);
        assert_eq!(quantile(&[7.0], 0.3), 7.0);
    }

    #[test]
    fn bad_options_and_shapes_are_refused() {
        let none: Vec<Vec<Vec<Metrics>>> = Vec::new();
        let f: [MetricFn; 0] = [];
        for (resamples, level) in [(0, 0.95), (10, 1.0), (10, 0.0)] {
            let o = BootstrapOptions {
                unit: Unit::Blocks,
                resamples,
                seed: 0,
                level,
            };
            assert!(paired(&none, &[], &f, &o).is_err());
        }
    }
}
