//! HOTA (Luiten et al. 2020) as TrackEval's `metrics/hota.py` computes it, over alpha = 0.05..0.95.

use super::assign::Assigner;
use super::numpy::{pairwise_sum, sparse_pairwise_sum};
use super::pairs::PairIndex;
use super::preprocess::SeqData;
use super::similarity::EPS;

/// Number of localisation thresholds.
pub const NUM_ALPHAS: usize = 19;

/// The thresholds `np.arange(0.05, 0.99, 0.05)`.
pub fn alphas() -> [f64; NUM_ALPHAS] {
    let mut a = [0.0; NUM_ALPHAS];
    for (i, v) in a.iter_mut().enumerate() {
        *v = 0.05 + i as f64 * 0.05;
    }
    a
}

type Arr = [f64; NUM_ALPHAS];

/// HOTA's accumulated and final values, each per alpha.
#[derive(Debug, Clone, PartialEq)]
pub struct Hota {
    /// True positives per alpha.
    pub tp: Arr,
    /// False negatives per alpha.
    pub fn_: Arr,
    /// False positives per alpha.
    pub fp: Arr,
    /// Association accuracy.
    pub ass_a: Arr,
    /// Association recall.
    pub ass_re: Arr,
    /// Association precision.
    pub ass_pr: Arr,
    /// Localisation accuracy.
    pub loc_a: Arr,
    /// Detection recall.
    pub det_re: Arr,
    /// Detection precision.
    pub det_pr: Arr,
    /// Detection accuracy.
    pub det_a: Arr,
    /// Higher-order tracking accuracy.
    pub hota: Arr,
    /// Open-world tracking accuracy.
    pub owta: Arr,
}

impl Hota {
    fn zeros() -> Hota {
        let z = [0.0; NUM_ALPHAS];
        Hota {
            tp: z,
            fn_: z,
            fp: z,
            ass_a: z,
            ass_re: z,
            ass_pr: z,
            loc_a: z,
            det_re: z,
            det_pr: z,
            det_a: z,
            hota: z,
            owta: z,
        }
    }

    fn finish(mut self) -> Hota {
        for a in 0..NUM_ALPHAS {
            let (tp, fn_, fp) = (self.tp[a], self.fn_[a], self.fp[a]);
            self.det_re[a] = tp / (tp + fn_).max(1.0);
            self.det_pr[a] = tp / (tp + fp).max(1.0);
            self.det_a[a] = tp / (tp + fn_ + fp).max(1.0);
            self.hota[a] = (self.det_a[a] * self.ass_a[a]).sqrt();
            self.owta[a] = (self.det_re[a] * self.ass_a[a]).sqrt();
        }
        self
    }

    /// The per-alpha arrays by TrackEval name, in its order: the float arrays, then the integer
    /// counts (`HOTA_TP`, `HOTA_FN`, `HOTA_FP`).
    pub fn arrays(&self) -> [(&'static str, &Arr); 12] {
        [
            ("HOTA", &self.hota),
            ("DetA", &self.det_a),
            ("AssA", &self.ass_a),
            ("DetRe", &self.det_re),
            ("DetPr", &self.det_pr),
            ("AssRe", &self.ass_re),
            ("AssPr", &self.ass_pr),
            ("LocA", &self.loc_a),
            ("OWTA", &self.owta),
            ("HOTA_TP", &self.tp),
            ("HOTA_FN", &self.fn_),
            ("HOTA_FP", &self.fp),
        ]
    }

    /// `HOTA(0)`: HOTA at the first threshold.
    pub fn hota0(&self) -> f64 {
        self.hota[0]
    }
    /// `LocA(0)`: LocA at the first threshold.
    pub fn loca0(&self) -> f64 {
        self.loc_a[0]
    }

    /// Evaluates one preprocessed sequence.
    pub fn eval(d: &SeqData) -> Hota {
        let mut res = Hota::zeros();
        if d.num_tracker_dets == 0 {
            res.fn_ = [d.num_gt_dets as f64; NUM_ALPHAS];
            res.loc_a = [1.0; NUM_ALPHAS];
            return res.finish();
        }
        if d.num_gt_dets == 0 {
            res.fp = [d.num_tracker_dets as f64; NUM_ALPHAS];
            res.loc_a = [1.0; NUM_ALPHAS];
            return res.finish();
        }
        let (ng, nt) = (d.num_gt_ids, d.num_tracker_ids);
        // Only pairs that overlap somewhere can gain alignment or be matched: index just those.
        let pairs = PairIndex::build(d, 0.0);
        let mut potential = vec![0.0f64; pairs.len()];
        let mut gt_count = vec![0.0f64; ng];
        let mut trk_count = vec![0.0f64; nt];
        let mut colsum = Vec::new();
        let mut rowsum = Vec::new();
        let mut buf = Vec::new();
        for t in 0..d.num_timesteps {
            let ts = d.timestep(t, &mut buf);
            let (g, k, sim) = (ts.gt_ids, ts.trk_ids, ts.sim);
            let m = k.len();
            colsum.clear();
            colsum.resize(m, 0.0);
            rowsum.clear();
            for i in 0..g.len() {
                let row = &sim[i * m..(i + 1) * m];
                for (c, &s) in colsum.iter_mut().zip(row) {
                    *c += s;
                }
                rowsum.push(pairwise_sum(row));
            }
            for (i, &gi) in g.iter().enumerate() {
                for (j, &tj) in k.iter().enumerate() {
                    let s = sim[i * m + j];
                    if s <= 0.0 {
                        continue; // adds exactly 0 in TrackEval's dense version
                    }
                    let denom = colsum[j] + rowsum[i] - s;
                    if denom > EPS {
                        if let Some(p) = pairs.find(gi, tj) {
                            potential[p] += s / denom;
                        }
                    }
                }
            }
            for &gi in g {
                gt_count[gi as usize] += 1.0;
            }
            for &tj in k {
                trk_count[tj as usize] += 1.0;
            }
        }
        let global: Vec<f64> = (0..pairs.len())
            .map(|p| {
                let (i, j) = pairs.ids(p);
                potential[p] / (gt_count[i] + trk_count[j] - potential[p])
            })
            .collect();

        let al = alphas();
        // matches[p][a]: frames in which pair p is matched at threshold alpha a.
        let mut matches: Vec<[u32; NUM_ALPHAS]> = vec![[0; NUM_ALPHAS]; pairs.len()];
        let mut score = Vec::new();
        let mut pair_of = Vec::new();
        let mut assigner = Assigner::default();
        let mut buf = Vec::new();
        for t in 0..d.num_timesteps {
            let ts = d.timestep(t, &mut buf);
            let (g, k, sim) = (ts.gt_ids, ts.trk_ids, ts.sim);
            if g.is_empty() {
                for a in 0..NUM_ALPHAS {
                    res.fp[a] += k.len() as f64;
                }
                continue;
            }
            if k.is_empty() {
                for a in 0..NUM_ALPHAS {
                    res.fn_[a] += g.len() as f64;
                }
                continue;
            }
            let m = k.len();
            score.clear();
            pair_of.clear();
            for (i, &gi) in g.iter().enumerate() {
                for (j, &tj) in k.iter().enumerate() {
                    let s = sim[i * m + j];
                    let p = if s > 0.0 { pairs.find(gi, tj) } else { None };
                    // TrackEval: global_alignment_score[g, t] * similarity; zero wherever s == 0.
                    score.push(match p {
                        Some(p) => global[p] * s,
                        None => 0.0,
                    });
                    pair_of.push(p.unwrap_or(usize::MAX));
                }
            }
            let (rows, cols) = assigner.maximize(g.len(), m, &score);
            for a in 0..NUM_ALPHAS {
                let thr = al[a] - EPS;
                let mut n = 0usize;
                let mut loc = 0.0;
                for (&r, &c) in rows.iter().zip(&cols) {
                    let s = sim[r * m + c];
                    if s >= thr {
                        n += 1;
                        loc += s;
                        matches[pair_of[r * m + c]][a] += 1;
                    }
                }
                res.tp[a] += n as f64;
                res.fn_[a] += (g.len() - n) as f64;
                res.fp[a] += (m - n) as f64;
                if n > 0 {
                    res.loc_a[a] += loc;
                }
            }
        }
        // TrackEval sums `matches_count * ass_a` over the dense gt-ids x tracker-ids array with
        // `np.sum`; the same pairwise order over the sparse pairs gives the same bits.
        let dense = ng * nt;
        let (mut ea, mut ere, mut epr) = (Vec::new(), Vec::new(), Vec::new());
        for a in 0..NUM_ALPHAS {
            ea.clear();
            ere.clear();
            epr.clear();
            for (p, mc) in matches.iter().enumerate() {
                let c = mc[a] as f64;
                if c == 0.0 {
                    continue;
                }
                let (i, j) = pairs.ids(p);
                let at = i * nt + j;
                ea.push((at, c * (c / (gt_count[i] + trk_count[j] - c).max(1.0))));
                ere.push((at, c * (c / gt_count[i].max(1.0))));
                epr.push((at, c * (c / trk_count[j].max(1.0))));
            }
            let tp = res.tp[a].max(1.0);
            res.ass_a[a] = sparse_pairwise_sum(dense, &ea) / tp;
            res.ass_re[a] = sparse_pairwise_sum(dense, &ere) / tp;
            res.ass_pr[a] = sparse_pairwise_sum(dense, &epr) / tp;
            res.loc_a[a] = res.loc_a[a].max(1e-10) / res.tp[a].max(1e-10);
        }
        res.finish()
    }

    /// Combines sequences as TrackEval does: sums of counts, TP-weighted averages of the association scores.
    #[allow(clippy::needless_range_loop)] // parallel per-alpha arrays read clearer by index
    pub fn combine<'a>(all: impl IntoIterator<Item = &'a Hota> + Clone) -> Hota {
        let mut res = Hota::zeros();
        let mut loc = [0.0; NUM_ALPHAS];
        for h in all.clone() {
            for a in 0..NUM_ALPHAS {
                res.tp[a] += h.tp[a];
                res.fn_[a] += h.fn_[a];
                res.fp[a] += h.fp[a];
            }
        }
        for h in all {
            for a in 0..NUM_ALPHAS {
                res.ass_re[a] += h.ass_re[a] * h.tp[a];
                res.ass_pr[a] += h.ass_pr[a] * h.tp[a];
                res.ass_a[a] += h.ass_a[a] * h.tp[a];
                loc[a] += h.loc_a[a] * h.tp[a];
            }
        }
        for a in 0..NUM_ALPHAS {
            let w = res.tp[a].max(1.0);
            res.ass_re[a] /= w;
            res.ass_pr[a] /= w;
            res.ass_a[a] /= w;
            res.loc_a[a] = loc[a].max(1e-10) / res.tp[a].max(1e-10);
        }
        res.finish()
    }
}
