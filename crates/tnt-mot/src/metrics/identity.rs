//! Identity metrics (IDF1, IDR, IDP; Ristani et al. 2016) as TrackEval's `metrics/identity.py` computes them.

use super::assign::Assigner;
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

const THRESHOLD: f64 = 0.5;
const BIG: f64 = 1e10;

impl Identity {
    /// Evaluates one preprocessed sequence: the min-cost bipartite identity matching of TrackEval,
    /// on the same `(G+T) x (G+T)` matrix so that ties between optimal matchings break the same way.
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
        let (ng, nt) = (d.num_gt_ids, d.num_tracker_ids);
        let pairs = PairIndex::build(d, THRESHOLD - 1e-12);
        let mut potential = vec![0.0f64; pairs.len()];
        let mut gt_count = vec![0.0f64; ng];
        let mut trk_count = vec![0.0f64; nt];
        for ts in d.timesteps() {
            let m = ts.trk_ids.len();
            for (i, &gi) in ts.gt_ids.iter().enumerate() {
                for (j, &tj) in ts.trk_ids.iter().enumerate() {
                    if ts.sim[i * m + j] >= THRESHOLD {
                        if let Some(p) = pairs.find(gi, tj) {
                            potential[p] += 1.0;
                        }
                    }
                }
                gt_count[gi as usize] += 1.0;
            }
            for &tj in ts.trk_ids {
                trk_count[tj as usize] += 1.0;
            }
        }
        // TrackEval's (G+T) x (G+T) cost fn_mat + fp_mat, built directly; fn and fp are split again below.
        let n = ng + nt;
        let mut cost = vec![0.0f64; n * n];
        for r in 0..ng {
            let row = &mut cost[r * n..(r + 1) * n];
            for (c, v) in row[..nt].iter_mut().enumerate() {
                *v = gt_count[r] + trk_count[c];
            }
            for (c, v) in row[nt..].iter_mut().enumerate() {
                *v = if c == r { gt_count[r] } else { BIG };
            }
        }
        for (p, &pm) in potential.iter().enumerate().take(pairs.len()) {
            let (r, c) = pairs.ids(p);
            cost[r * n + c] = (gt_count[r] - pm) + (trk_count[c] - pm);
        }
        for t in 0..nt {
            let row = &mut cost[(ng + t) * n..(ng + t + 1) * n];
            for (c, v) in row[..nt].iter_mut().enumerate() {
                *v = if c == t { trk_count[c] } else { BIG };
            }
        }
        let (rows, cols) = Assigner::default().minimize(n, n, &cost);
        let (mut idfn, mut idfp) = (0.0, 0.0);
        for (&r, &c) in rows.iter().zip(&cols) {
            let (f, p) = match (r < ng, c < nt) {
                (true, true) => {
                    let pm = pairs.find(r as u32, c as u32).map_or(0.0, |p| potential[p]);
                    (gt_count[r] - pm, trk_count[c] - pm)
                }
                (true, false) => (if c - nt == r { gt_count[r] } else { BIG }, 0.0),
                (false, true) => (0.0, if r - ng == c { trk_count[c] } else { BIG }),
                (false, false) => (0.0, 0.0),
            };
            idfn += f;
            idfp += p;
        }
        res.idfn = idfn as i64;
        res.idfp = idfp as i64;
        res.idtp = gt_count.iter().sum::<f64>() as i64 - res.idfn;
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
