//! Edge costs. Every cost depends only on its two tracklets, so all edges are scored once, up front,
//! in large parallel batches ([`EdgeScorer`]). [`MotionCost`] is the hand-made baseline.

use rayon::prelude::*;

use crate::appearance::Embeddings;
use crate::config::TrackerConfig;
use crate::error::TrackError;
use crate::graph::{boundary_error, Graph};
use crate::tracklet::Tracklet;

/// Scores every edge of a graph: cost = log((1-p)/p), negative for likely-same pairs.
pub trait EdgeScorer: Sync {
    /// One cost per `graph.edges[k]`; `image` is the frame size `(width, height)`; `emb` holds
    /// one embedding per detection that the tracklets' `sources` index, when there are images.
    fn costs(
        &self,
        tracklets: &[Tracklet],
        graph: &Graph,
        image: (f64, f64),
        emb: Option<&Embeddings>,
    ) -> Result<Vec<f64>, TrackError>;

    /// Whether the costs read appearance themselves when embeddings exist (`with_embeddings`);
    /// then no appearance model is stacked on them by default.
    fn reads_appearance(&self, _with_embeddings: bool) -> bool {
        false
    }
}

/// A hand-made motion cost: `-(bias - w_err * e - w_size * |ln(h1/h2)| - w_gap * gap / max_gap)`,
/// with `e` the normalised centre extrapolation error across the gap.
#[derive(Debug, Clone)]
pub struct MotionCost {
    /// Parameters (the `motion_*` fields are used).
    pub cfg: TrackerConfig,
}

impl MotionCost {
    /// The cost of one ordered pair (`a` ends first).
    pub fn pair(&self, a: &Tracklet, b: &Tracklet) -> f64 {
        let c = &self.cfg;
        let (first, second) = if a.end() <= b.end() { (a, b) } else { (b, a) };
        let (ex, ey, m, gap) = boundary_error(first, second, c.gate_fit_frames);
        let e = (ex * ex + ey * ey).sqrt() / m;
        let h1 = first.boxes[first.len() - 1].h;
        let h2 = second.boxes[0].h;
        let logit = c.motion_bias
            - c.motion_err_weight * e
            - c.motion_size_weight * (h1 / h2).ln().abs()
            - c.motion_gap_weight * gap / c.max_gap.max(1) as f64;
        -logit
    }
}

/// Every edge's cost from a function of its two tracklets, in parallel.
pub fn pairwise(
    tracklets: &[Tracklet],
    graph: &Graph,
    cost: impl Fn(&Tracklet, &Tracklet) -> f64 + Sync,
) -> Vec<f64> {
    graph
        .edges
        .par_iter()
        .map(|&(i, j)| cost(&tracklets[i], &tracklets[j]))
        .collect()
}

impl EdgeScorer for MotionCost {
    fn costs(
        &self,
        tracklets: &[Tracklet],
        graph: &Graph,
        _image: (f64, f64),
        _emb: Option<&Embeddings>,
    ) -> Result<Vec<f64>, TrackError> {
        Ok(pairwise(tracklets, graph, |a, b| self.pair(a, b)))
    }
}
