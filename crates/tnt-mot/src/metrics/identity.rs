//! Identity metrics (IDF1, IDR, IDP; Ristani et al. 2016) as TrackEval's `metrics/identity.py` computes them.

use super::assign::max_matching;
use super::pairs::PairIndex;
use super::preprocess::SeqData;

/// Identity counts and scores.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Identity {
    /// Identity true positives.
    pub idtp: i64,
    /// Identity false negatives.
    pub idfn: i64,
    /// Identity false positives.
    pub idfp: i64,
    /// Identity recall.
    pub idr: f64,
    /// Identity precision.
    pub idp: f64,
    /// Identity F1.
    pub idf1: f64,
}

/// The IoU at which a gt box and a tracker box count as the same identity.
pub(crate) const THRESHOLD: f64 = 0.5;

/// The IDF1 matching of a sequence's gt and tracker identities.
pub(crate) struct Matching {
    /// Every (gt, tracker) pair of relabelled ids that ever overlap at [`THRESHOLD`].
    pub ends: Vec<(usize, usize)>,
    /// Each pair's potential matches: the frames in which its boxes overlap at [`THRESHOLD`].
    pub potential: Vec<f64>,
    /// The pairs (indices into `ends`) of one optimal one-to-one matching.
    pub chosen: Vec<usize>,
    /// Their summed potential: the IDTP.
    pub matched: f64,
}

impl Matching {
    /// The matching of `d` (which must hold gt and tracker boxes), as TrackEval finds it.
    pub fn of(d: &SeqData) -> Matching {
        let pairs = PairIndex::build(d, THRESHOLD - 1e-12);
        let mut potential = vec![0.0f64; pairs.len()];
        let mut buf = Vec::new();
        for t in 0..d.num_timesteps {
            let ts = d.timestep(t, &mut buf);
            let m = ts.trk_ids.len();
            for (i, &gi) in ts.gt_ids.iter().enumerate() {
                for (j, &tj) in ts.trk_ids.iter().enumerate() {
                    if ts.sim[i * m + j] >= THRESHOLD {
                        if let Some(p) = pairs.find(gi, tj) {
                            potential[p] += 1.0;
                        }
                    }
                }
            }
        }
        let ends: Vec<(usize, usize)> = (0..pairs.len()).map(|p| pairs.ids(p)).collect();
        let (matched, chosen) = max_matching(d.num_gt_ids, d.num_tracker_ids, &ends, &potential);
        Matching {
            ends,
            potential,
            chosen,
            matched,
        }
    }
}

/// The tracker identity (relabelled) that the IDF1 matching gives each gt identity (relabelled),
/// if any; all `None` when either side has no boxes.
pub(crate) fn assigned(d: &SeqData) -> Vec<Option<u32>> {
    let mut out = vec![None; d.num_gt_ids];
    if d.num_gt_dets > 0 && d.num_tracker_dets > 0 {
        let m = Matching::of(d);
        for &k in &m.chosen {
            if m.potential[k] > 0.0 {
                out[m.ends[k].0] = Some(m.ends[k].1 as u32);
            }
        }
    }
    out
}

impl Identity {
    /// Evaluates one preprocessed sequence: TrackEval's min-cost bipartite identity matching, solved
    /// exactly per connected component of the overlapping (gt, tracker) pairs.
    pub fn eval(d: &SeqData) -> Identity {
        let mut res = Identity::default();
        if d.num_tracker_dets == 0 {
            res.idfn = d.num_gt_dets as i64;
            return res;
        }
        if d.num_gt_dets == 0 {
            res.idfp = d.num_tracker_dets as i64;
            return res;
        }
        // TrackEval solves a (G+T) x (G+T) assignment whose optimum leaves IDFN = G - m and
        // IDFP = T - m, m the largest sum of potential matches over one-to-one gt-tracker pairs.
        // So every optimal matching gives the same counts, and m is found per connected component
        // of the pairs that ever overlap: memory and time follow the overlapping pairs, not G x T.
        // (G and T, TrackEval's sums of per-id box counts, are the box counts.)
        let matched = Matching::of(d).matched;
        res.idtp = matched as i64;
        res.idfn = (d.num_gt_dets as f64 - matched) as i64;
        res.idfp = (d.num_tracker_dets as f64 - matched) as i64;
        res.finish()
    }

    fn finish(mut self) -> Identity {
        let (tp, fn_, fp) = (self.idtp as f64, self.idfn as f64, self.idfp as f64);
        self.idr = tp / (tp + fn_).max(1.0);
        self.idp = tp / (tp + fp).max(1.0);
        self.idf1 = tp / (tp + 0.5 * fp + 0.5 * fn_).max(1.0);
        self
    }

    /// Combines sequences: counts summed, scores recomputed.
    pub fn combine<'a>(all: impl IntoIterator<Item = &'a Identity>) -> Identity {
        let mut r = Identity::default();
        for c in all {
            r.idtp += c.idtp;
            r.idfn += c.idfn;
            r.idfp += c.idfp;
        }
        r.finish()
    }
}

#[cfg(test)]
mod tests {
    use crate::metrics::assign::{max_matched, max_matching};
    use proptest::prelude::*;

    /// TrackEval's formulation: the `(G+T) x (G+T)` cost fn + fp, solved whole; returns G + T -
    /// the optimal cost halved, i.e. the matched potential.
    fn dense(ng: usize, nt: usize, pairs: &[(usize, usize, f64)]) -> f64 {
        let (gc, tc) = (vec![1000.0; ng], vec![1000.0; nt]);
        let mut pm = vec![0.0; ng * nt];
        pairs.iter().for_each(|&(g, t, w)| pm[g * nt + t] = w);
        let n = ng + nt;
        let big = 1e10;
        let mut cost = vec![0.0; n * n];
        for r in 0..n {
            for c in 0..n {
                cost[r * n + c] = match (r < ng, c < nt) {
                    (true, true) => gc[r] + tc[c] - 2.0 * pm[r * nt + c],
                    (true, false) => {
                        if c - nt == r {
                            gc[r]
                        } else {
                            big
                        }
                    }
                    (false, true) => {
                        if r - ng == c {
                            tc[c]
                        } else {
                            big
                        }
                    }
                    (false, false) => 0.0,
                };
            }
        }
        let (rows, cols) = lsap::solve(n, n, &cost, false).unwrap();
        let total: f64 = rows.iter().zip(&cols).map(|(&r, &c)| cost[r * n + c]).sum();
        (gc.iter().sum::<f64>() + tc.iter().sum::<f64>() - total) / 2.0
    }

    proptest! {
        #[test]
        fn components_give_trackevals_optimum(
            ng in 1usize..9,
            nt in 1usize..9,
            raw in proptest::collection::vec((0usize..9, 0usize..9, 1u32..60), 0..30),
        ) {
            let mut pairs: Vec<(usize, usize, f64)> = raw
                .into_iter()
                .filter(|&(g, t, _)| g < ng && t < nt)
                .map(|(g, t, w)| (g, t, w as f64))
                .collect();
            pairs.sort_by_key(|a| (a.0, a.1));
            pairs.dedup_by(|a, b| (a.0, a.1) == (b.0, b.1));
            let ends: Vec<(usize, usize)> = pairs.iter().map(|&(g, t, _)| (g, t)).collect();
            let weight: Vec<f64> = pairs.iter().map(|p| p.2).collect();
            prop_assert_eq!(max_matched(ng, nt, &ends, &weight), dense(ng, nt, &pairs));
            // The chosen pairs are one to one and add up to that optimum.
            let (total, chosen) = max_matching(ng, nt, &ends, &weight);
            let sum: f64 = chosen.iter().map(|&k| weight[k]).sum();
            prop_assert_eq!(sum, total);
            let mut g: Vec<usize> = chosen.iter().map(|&k| ends[k].0).collect();
            let mut t: Vec<usize> = chosen.iter().map(|&k| ends[k].1).collect();
            g.sort_unstable();
            t.sort_unstable();
            let n = chosen.len();
            g.dedup();
            t.dedup();
            prop_assert!(g.len() == n && t.len() == n);
        }
    }
}
