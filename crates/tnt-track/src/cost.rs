//! Edge costs. Every cost depends only on its two tracklets, so all edges are scored once, up front,
//! in large parallel batches ([`EdgeScorer`]). [`MotionCost`] is the hand-made baseline.

use rayon::prelude::*;

use crate::config::TrackerConfig;
use crate::graph::{gap_error, Graph};
use crate::tracklet::Tracklet;

/// Scores every edge of a graph: cost = log((1-p)/p), negative for likely-same pairs.
pub trait EdgeScorer: Sync {
    /// One cost per `graph.edges[k]`; `image` is the frame size `(width, height)`.
    fn costs(
        &self,
        tracklets: &[Tracklet],
        graph: &Graph,
        image: (f64, f64),
    ) -> Result<Vec<f64>, String>;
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
        let (ex, ey, m, gap) = if second.start > first.end() {
            let (ex, ey, m) = gap_error(first, second, c.gate_fit_frames);
            (ex, ey, m, (second.start - first.end()) as f64)
        } else {
            // Small overlap: compare boxes in the first overlapping frame.
            let f = second.start;
            let (p, q) = (
                first.at(f).copied().unwrap_or(first.boxes[first.len() - 1]),
                second.boxes[0],
            );
            let m = p.w.min(p.h).min(q.w).min(q.h).max(1e-9);
            (
                ((p.x + p.w / 2.0) - (q.x + q.w / 2.0)).abs(),
                ((p.y + p.h / 2.0) - (q.y + q.h / 2.0)).abs(),
                m,
                0.0,
            )
        };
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

impl EdgeScorer for MotionCost {
    fn costs(
        &self,
        tracklets: &[Tracklet],
        graph: &Graph,
        _image: (f64, f64),
    ) -> Result<Vec<f64>, String> {
        Ok(graph
            .edges
            .par_iter()
            .map(|&(i, j)| self.pair(&tracklets[i], &tracklets[j]))
            .collect())
    }
}
