//! Appearance in the tracker: per-detection embeddings (L2-normalised rows), the frame-to-frame
//! similarity gate, per-tracklet appearance summaries, and the appearance edge model that stacks
//! embedding similarities on top of a location edge cost.

use crate::error::TrackError;
use crate::linear::LinearModel;
use crate::tracklet::{AppearanceSim, NoAppearance, Tracklet};

/// Boxes at each end of a tracklet averaged into its head and tail appearance.
pub const END_BOXES: usize = 5;

/// Boxes averaged into a tracklet's whole-track appearance: all of them up to this many, else
/// this many spread evenly from its first box to its last ([`mean_positions`]). A tracklet's
/// embeddings change slowly along it, so the mean barely moves, and a long tracklet needs only
/// this many crops embedded besides its ends.
pub const MEAN_BOXES: usize = 16;

/// The positions (into a tracklet of `n` boxes) averaged into its whole-track appearance: every
/// box when `n <= MEAN_BOXES`, else [`MEAN_BOXES`] positions spread evenly over `0..n`, the first
/// and last included.
pub fn mean_positions(n: usize) -> impl Iterator<Item = usize> {
    let m = MEAN_BOXES.min(n);
    (0..m).map(move |i| {
        if m == n {
            i
        } else {
            // i * (n - 1) / (m - 1) rounded, in integers (here n > m = MEAN_BOXES >= 2).
            (2 * i * (n - 1) + (m - 1)) / (2 * (m - 1))
        }
    })
}

/// The positions (into a tracklet of `n` boxes) averaged into its head and tail appearance: its
/// first and last [`END_BOXES`] (all of them, twice, when it is shorter).
fn end_positions(n: usize) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
    let k = END_BOXES.min(n);
    (0..k, n - k..n)
}

/// The positions (into a tracklet of `n` boxes) whose embeddings [`track_appearance`] reads: its
/// first and last [`END_BOXES`] and its [`mean_positions`], in increasing order, each once.
pub fn read_positions(n: usize) -> Vec<usize> {
    let (head, tail) = end_positions(n);
    let mut p: Vec<usize> = head.chain(tail).chain(mean_positions(n)).collect();
    p.sort_unstable();
    p.dedup();
    p
}

/// Names of the appearance edge model's features, in order.
pub const STACK_FEATURES: [&str; 3] = ["location_logit", "app_cos_boundary", "app_cos_mean"];

/// One embedding row per detection, each L2-normalised.
#[derive(Debug, Clone, PartialEq)]
pub struct Embeddings {
    dim: usize,
    data: Vec<f32>,
}

fn normalise(v: &mut [f32]) {
    let n = v.iter().map(|x| x * x).sum::<f32>().sqrt();
    if n > 0.0 {
        v.iter_mut().for_each(|x| *x /= n);
    }
}

fn dot(a: &[f32], b: &[f32]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum::<f32>() as f64
}

impl Embeddings {
    /// Wraps `data` (`rows x dim`, row-major); rows are L2-normalised here.
    pub fn new(dim: usize, mut data: Vec<f32>) -> Result<Embeddings, TrackError> {
        if dim == 0 || !data.len().is_multiple_of(dim) {
            return Err(TrackError::EmbeddingShape {
                values: data.len(),
                dim,
            });
        }
        if data.iter().any(|x| !x.is_finite()) {
            return Err(TrackError::EmbeddingNonFinite);
        }
        data.chunks_exact_mut(dim).for_each(normalise);
        Ok(Embeddings { dim, data })
    }

    /// Embedding size.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data.len() / self.dim
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    /// The rows `idx`, in that order.
    pub fn select(&self, idx: &[usize]) -> Embeddings {
        let mut data = Vec::with_capacity(idx.len() * self.dim);
        for &i in idx {
            data.extend_from_slice(self.row(i));
        }
        Embeddings {
            dim: self.dim,
            data,
        }
    }

    /// Adds Gaussian noise of standard deviation `sigma` to every value and re-normalises (the
    /// paper's robustness experiment).
    pub fn into_noisy(mut self, sigma: f64, rng: &mut crate::rng::Rng) -> Embeddings {
        for x in &mut self.data {
            *x += (sigma * rng.normal()) as f32;
        }
        self.data.chunks_exact_mut(self.dim).for_each(normalise);
        self
    }
}

/// The association's appearance lookup: the embeddings, or none.
pub fn sim(emb: Option<&Embeddings>) -> &dyn AppearanceSim {
    match emb {
        Some(e) => e,
        None => &NoAppearance,
    }
}

impl AppearanceSim for Embeddings {
    fn similarity(&self, a: usize, b: usize) -> Option<f64> {
        (a < self.len() && b < self.len()).then(|| dot(self.row(a), self.row(b)))
    }
}

/// A tracklet's appearance: the normalised mean embedding of its first and last [`END_BOXES`]
/// boxes and of its [`mean_positions`] (all its boxes, up to [`MEAN_BOXES`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackAppearance {
    /// Mean of the first boxes.
    pub head: Vec<f32>,
    /// Mean of the last boxes.
    pub tail: Vec<f32>,
    /// Mean of all boxes.
    pub mean: Vec<f32>,
}

/// Summarises tracklet `t` (whose `sources` index `emb`).
pub fn track_appearance(t: &Tracklet, emb: &Embeddings) -> TrackAppearance {
    let d = emb.dim();
    // The normalised mean of the embeddings at these positions of the tracklet.
    let avg = |positions: &mut dyn Iterator<Item = usize>| {
        let mut v = vec![0.0f32; d];
        for p in positions {
            v.iter_mut()
                .zip(emb.row(t.sources[p]))
                .for_each(|(a, b)| *a += b);
        }
        normalise(&mut v);
        v
    };
    let n = t.sources.len();
    let (mut head, mut tail) = end_positions(n);
    TrackAppearance {
        head: avg(&mut head),
        tail: avg(&mut tail),
        mean: avg(&mut mean_positions(n)),
    }
}

/// Appearance features of an edge whose `first` tracklet ends first: cosine of first's tail to
/// second's head, and of their appearance means ([`mean_positions`]).
pub fn app_features(first: &TrackAppearance, second: &TrackAppearance) -> [f64; 2] {
    [
        dot(&first.tail, &second.head),
        dot(&first.mean, &second.mean),
    ]
}

/// The appearance edge model's input ([`STACK_FEATURES`]): the location model's logit and the
/// edge's [`app_features`].
pub fn stack_features(location_logit: f64, app: [f64; 2]) -> [f64; 3] {
    [location_logit, app[0], app[1]]
}

/// Stacks appearance on a location cost: logit = model([`stack_features`]); returns the new cost
/// `-logit` = log((1-p)/p).
pub fn stacked_cost(model: &LinearModel, location_cost: f64, app: [f64; 2]) -> f64 {
    -model.logit(&stack_features(-location_cost, app))
}

/// A whitened principal-component projection of embeddings to `d` rows: `rows = basis · (e − mean)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Pca {
    /// Embedding size.
    pub dim: usize,
    /// Number of components kept.
    pub d: usize,
    /// Mean embedding (`dim`).
    pub mean: Vec<f32>,
    /// Components scaled by 1/sqrt(variance), strongest first (`d x dim`, row-major).
    pub basis: Vec<f32>,
    /// Variance along each kept component.
    pub variances: Vec<f64>,
    /// Fraction of the total variance the kept components explain.
    pub explained: f64,
}

/// Fits a whitened PCA with `d` components to the rows `idx` of `emb` (all rows if empty).
/// Component signs are fixed (largest-magnitude entry positive), so the fit is deterministic.
pub fn pca(emb: &Embeddings, idx: &[usize], d: usize) -> Result<Pca, TrackError> {
    let dim = emb.dim();
    let all: Vec<usize>;
    let idx = if idx.is_empty() {
        all = (0..emb.len()).collect();
        &all
    } else {
        idx
    };
    if d == 0 || d > dim {
        return Err(TrackError::PcaComponents { components: d, dim });
    }
    if idx.len() <= d {
        return Err(TrackError::PcaTooFew {
            samples: idx.len(),
            components: d,
        });
    }
    let n = idx.len();
    let mut mean = vec![0.0f64; dim];
    for &i in idx {
        mean.iter_mut()
            .zip(emb.row(i))
            .for_each(|(m, &x)| *m += x as f64);
    }
    mean.iter_mut().for_each(|m| *m /= n as f64);
    let x = nalgebra::DMatrix::<f64>::from_fn(n, dim, |r, c| emb.row(idx[r])[c] as f64 - mean[c]);
    let cov = (x.transpose() * &x) / (n - 1) as f64;
    let eig = nalgebra::SymmetricEigen::new(cov);
    let mut order: Vec<usize> = (0..dim).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let total: f64 = eig.eigenvalues.iter().map(|v| v.max(0.0)).sum();
    let mut basis = Vec::with_capacity(d * dim);
    let mut variances = Vec::with_capacity(d);
    for &k in &order[..d] {
        let var = eig.eigenvalues[k].max(1e-12);
        let v = eig.eigenvectors.column(k);
        let big = v
            .iter()
            .fold(0.0f64, |m, &x| if x.abs() > m.abs() { x } else { m });
        let sign = if big < 0.0 { -1.0 } else { 1.0 };
        basis.extend(v.iter().map(|&x| (sign * x / var.sqrt()) as f32));
        variances.push(var);
    }
    let explained = variances.iter().sum::<f64>() / total.max(1e-12);
    Ok(Pca {
        dim,
        d,
        mean: mean.iter().map(|&m| m as f32).collect(),
        basis,
        variances,
        explained,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use tnt_mot::records::BBox;

    fn track(start: u32, sources: Vec<usize>) -> Tracklet {
        let n = sources.len();
        Tracklet {
            start,
            boxes: vec![BBox::new(0.0, 0.0, 1.0, 1.0); n],
            scores: vec![1.0; n],
            sources,
        }
    }

    #[test]
    fn rows_are_normalised_and_similarity_is_cosine() {
        let e = Embeddings::new(2, vec![3.0, 4.0, 0.0, 2.0, -1.0, 0.0]).unwrap();
        assert_eq!(e.len(), 3);
        assert!((e.row(0)[0] - 0.6).abs() < 1e-6);
        assert!((e.similarity(0, 1).unwrap() - 0.8).abs() < 1e-6);
        assert!((e.similarity(0, 2).unwrap() + 0.6).abs() < 1e-6);
        assert_eq!(e.similarity(0, 3), None);
        assert!(Embeddings::new(2, vec![1.0; 3]).is_err());
        assert!(Embeddings::new(2, vec![f32::NAN, 1.0]).is_err());
        let s = e.select(&[2, 0]);
        assert_eq!(s.row(1), e.row(0));
    }

    #[test]
    fn pca_finds_the_strong_direction_and_whitens() {
        // Points spread 10x more along (1, 1, 0) than along (1, -1, 0), a little along z.
        let mut rng = crate::rng::Rng::new(4);
        let mut data = Vec::new();
        for _ in 0..2000 {
            let (a, b, c) = (rng.normal(), 0.1 * rng.normal(), 0.01 * rng.normal());
            data.extend([(5.0 + a + b) as f32, (5.0 + a - b) as f32, (5.0 + c) as f32]);
        }
        // Rows are unit-normalised by Embeddings::new; the structure survives.
        let e = Embeddings::new(3, data).unwrap();
        let p = pca(&e, &[], 2).unwrap();
        assert!(p.variances[0] > 20.0 * p.variances[1], "{:?}", p.variances);
        assert!(p.explained > 0.99, "{}", p.explained);
        let dir: Vec<f32> = p.basis[..3].to_vec();
        let n = dir.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((dir[0] / n - dir[1] / n).abs() < 0.05, "{dir:?}");
        // Whitened: each projected row has unit variance over the data.
        for k in 0..2 {
            let mut s2 = 0.0f64;
            let mut out = [0.0f32; 2];
            for i in 0..e.len() {
                for (o, b) in out.iter_mut().zip(p.basis.chunks_exact(3)) {
                    *o = (0..3).map(|c| (e.row(i)[c] - p.mean[c]) * b[c]).sum();
                }
                s2 += (out[k] as f64).powi(2);
            }
            let var = s2 / (e.len() - 1) as f64;
            assert!((var - 1.0).abs() < 0.02, "row {k}: variance {var}");
        }
        assert!(pca(&e, &[0, 1], 2).is_err());
        assert!(pca(&e, &[], 4).is_err());
    }

    #[test]
    fn the_mean_reads_every_box_up_to_mean_boxes_then_an_even_spread() {
        for n in 1..=MEAN_BOXES {
            assert_eq!(
                mean_positions(n).collect::<Vec<_>>(),
                (0..n).collect::<Vec<_>>()
            );
            assert_eq!(read_positions(n), (0..n).collect::<Vec<_>>());
        }
        for n in [MEAN_BOXES + 1, 31, 100, 1001] {
            let p: Vec<usize> = mean_positions(n).collect();
            assert_eq!(p.len(), MEAN_BOXES);
            assert_eq!((p[0], p[MEAN_BOXES - 1]), (0, n - 1));
            // Strictly increasing, with steps that differ by at most one.
            let steps: Vec<usize> = p.windows(2).map(|w| w[1] - w[0]).collect();
            assert!(steps.iter().all(|&s| s >= 1), "{n}: {p:?}");
            let (lo, hi) = (steps.iter().min().unwrap(), steps.iter().max().unwrap());
            assert!(hi - lo <= 1, "{n}: {p:?}");
            let r = read_positions(n);
            assert!(r.windows(2).all(|w| w[0] < w[1]));
            assert!((0..END_BOXES)
                .chain(n - END_BOXES..n)
                .all(|i| r.contains(&i)));
            assert!(p.iter().all(|i| r.contains(i)));
            assert!(r.len() <= MEAN_BOXES + 2 * END_BOXES);
        }
        assert_eq!(mean_positions(0).count(), 0);
        assert!(read_positions(0).is_empty());
    }

    #[test]
    fn tracklet_ends_and_features() {
        // Rows: 0..6 look like person A (x axis), 6..12 like person B (y axis).
        let mut data = Vec::new();
        for i in 0..12 {
            if i < 6 {
                data.extend([1.0, 0.1 * i as f32]);
            } else {
                data.extend([0.1, 1.0]);
            }
        }
        let e = Embeddings::new(2, data).unwrap();
        let a = track_appearance(&track(1, (0..6).collect()), &e);
        let same = track_appearance(&track(10, vec![0, 1]), &e);
        let other = track_appearance(&track(10, (6..12).collect()), &e);
        let fs = app_features(&a, &same);
        let fo = app_features(&a, &other);
        assert!(fs[0] > 0.9 && fs[1] > 0.9, "{fs:?}");
        assert!(fo[0] < 0.5 && fo[1] < 0.5, "{fo:?}");
        // The stacked cost prefers the same-looking continuation at equal location cost.
        let m = LinearModel {
            mean: vec![0.0; 3],
            std: vec![1.0; 3],
            weights: vec![1.0, 2.0, 2.0],
            bias: -1.0,
            jitter_power: 0.0,
        };
        assert!(stacked_cost(&m, 0.0, fs) < stacked_cost(&m, 0.0, fo));
    }
}
