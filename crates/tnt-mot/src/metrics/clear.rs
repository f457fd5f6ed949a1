//! CLEAR MOT (Bernardin & Stiefelhagen 2008) as TrackEval's `metrics/clear.py` computes it.

use super::assign::Assigner;
use super::preprocess::SeqData;
use super::similarity::EPS;

/// CLEAR MOT counts and scores for one sequence or a combination.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Clear {
    /// Matched boxes.
    pub tp: i64,
    /// Missed gt boxes.
    pub fn_: i64,
    /// Unmatched tracker boxes.
    pub fp: i64,
    /// Identity switches.
    pub idsw: i64,
    /// Mostly tracked trajectories (> 80% matched).
    pub mt: i64,
    /// Partially tracked trajectories.
    pub pt: i64,
    /// Mostly lost trajectories (< 20% matched).
    pub ml: i64,
    /// Fragmentations.
    pub frag: i64,
    /// Frames counted (`CLR_Frames`).
    pub frames: i64,
    /// Sum of IoU over matches (`MOTP_sum`).
    pub motp_sum: f64,
    /// Multiple object tracking accuracy.
    pub mota: f64,
    /// Multiple object tracking precision (mean matched IoU).
    pub motp: f64,
    /// MODA.
    pub moda: f64,
    /// Recall.
    pub re: f64,
    /// Precision.
    pub pr: f64,
    /// MT ratio.
    pub mtr: f64,
    /// PT ratio.
    pub ptr: f64,
    /// ML ratio.
    pub mlr: f64,
    /// Soft MOTA.
    pub smota: f64,
    /// Detection F1.
    pub f1: f64,
    /// False positives per frame.
    pub fp_per_frame: f64,
    /// MOTA with log10 identity switches.
    pub motal: f64,
}

/// Match threshold on IoU.
const THRESHOLD: f64 = 0.5;

/// CLEAR's matches of a sequence, timestep by timestep.
pub(crate) struct StepMatches {
    /// (gt id, tracker id) of every match, relabelled ids, in time order.
    pairs: Vec<(u32, u32)>,
    /// Where each timestep's matches start in `pairs`, and where the last one's end.
    off: Vec<usize>,
}

impl StepMatches {
    /// The matches [`Clear::eval`] counts on `d`.
    pub(crate) fn of(d: &SeqData) -> StepMatches {
        let mut pairs = Vec::new();
        let mut off = vec![0; d.num_timesteps + 1];
        Clear::eval_with(d, |t, gi, tj| {
            pairs.push((gi, tj));
            off[t + 1] = pairs.len();
        });
        // A timestep without matches ends where the one before it does.
        for t in 1..off.len() {
            off[t] = off[t].max(off[t - 1]);
        }
        StepMatches { pairs, off }
    }

    /// The (gt id, tracker id) matches of timestep `t`.
    pub(crate) fn at(&self, t: usize) -> &[(u32, u32)] {
        &self.pairs[self.off[t]..self.off[t + 1]]
    }
}

impl Clear {
    /// Evaluates one preprocessed sequence.
    pub fn eval(d: &SeqData) -> Clear {
        Clear::eval_with(d, |_, _, _| {})
    }

    /// [`Clear::eval`], calling `on_match(timestep, gt id, tracker id)` (relabelled ids) for every
    /// match it counts, in time order.
    pub fn eval_with(d: &SeqData, mut on_match: impl FnMut(usize, u32, u32)) -> Clear {
        let mut res = Clear::default();
        if d.num_tracker_dets == 0 {
            res.fn_ = d.num_gt_dets as i64;
            res.ml = d.num_gt_ids as i64;
            res.mlr = 1.0;
            return res;
        }
        if d.num_gt_dets == 0 {
            res.fp = d.num_tracker_dets as i64;
            res.mlr = 1.0;
            return res;
        }
        let ng = d.num_gt_ids;
        let mut gt_count = vec![0i64; ng];
        let mut gt_matched = vec![0i64; ng];
        let mut gt_frag = vec![0i64; ng];
        const NONE: u32 = u32::MAX;
        let mut prev_tracker = vec![NONE; ng];
        let mut prev_step = vec![NONE; ng];
        let mut was_tracked = vec![false; ng];
        let mut score = Vec::new();
        let mut assigner = Assigner::default();
        let mut buf = Vec::new();
        for t in 0..d.num_timesteps {
            let ts = d.timestep(t, &mut buf);
            let (g, k, sim) = (ts.gt_ids, ts.trk_ids, ts.sim);
            if g.is_empty() {
                res.fp += k.len() as i64;
                continue;
            }
            if k.is_empty() {
                res.fn_ += g.len() as i64;
                for &gi in g {
                    gt_count[gi as usize] += 1;
                }
                continue;
            }
            let m = k.len();
            score.clear();
            for (i, &gi) in g.iter().enumerate() {
                let prev = prev_step[gi as usize];
                for (j, &tj) in k.iter().enumerate() {
                    let s = sim[i * m + j];
                    let cont = if prev != NONE && prev == tj {
                        1000.0
                    } else {
                        0.0
                    };
                    score.push(if s < THRESHOLD - EPS { 0.0 } else { cont + s });
                }
            }
            let (rows, cols) = assigner.maximize(g.len(), m, &score);
            for &gi in g {
                gt_count[gi as usize] += 1;
            }
            for (slot, now) in was_tracked.iter_mut().zip(&prev_step) {
                *slot = *now != NONE;
            }
            prev_step.fill(NONE);
            let mut n = 0i64;
            // TrackEval adds each frame's `sum(...)` of the matched IoUs to MOTP_sum.
            let mut frame_sum = 0.0;
            for (&r, &c) in rows.iter().zip(&cols) {
                if score[r * m + c] <= EPS {
                    continue;
                }
                let (gi, tj) = (g[r] as usize, k[c]);
                if prev_tracker[gi] != NONE && prev_tracker[gi] != tj {
                    res.idsw += 1;
                }
                gt_matched[gi] += 1;
                on_match(t, g[r], tj);
                prev_tracker[gi] = tj;
                prev_step[gi] = tj;
                n += 1;
                frame_sum += sim[r * m + c];
            }
            res.motp_sum += frame_sum;
            for i in 0..ng {
                if !was_tracked[i] && prev_step[i] != NONE {
                    gt_frag[i] += 1;
                }
            }
            res.tp += n;
            res.fn_ += g.len() as i64 - n;
            res.fp += m as i64 - n;
        }
        for i in 0..ng {
            if gt_count[i] > 0 {
                let ratio = gt_matched[i] as f64 / gt_count[i] as f64;
                if ratio > 0.8 {
                    res.mt += 1;
                } else if ratio >= 0.2 {
                    res.pt += 1;
                }
            }
        }
        res.ml = ng as i64 - res.mt - res.pt;
        res.frag = gt_frag.iter().filter(|&&f| f > 0).map(|f| f - 1).sum();
        res.frames = d.num_timesteps as i64;
        res.finish()
    }

    fn finish(mut self) -> Clear {
        let (tp, fn_, fp, idsw) = (
            self.tp as f64,
            self.fn_ as f64,
            self.fp as f64,
            self.idsw as f64,
        );
        let ids = (self.mt + self.ml + self.pt) as f64;
        self.mtr = self.mt as f64 / ids.max(1.0);
        self.mlr = self.ml as f64 / ids.max(1.0);
        self.ptr = self.pt as f64 / ids.max(1.0);
        self.re = tp / (tp + fn_).max(1.0);
        self.pr = tp / (tp + fp).max(1.0);
        self.moda = (tp - fp) / (tp + fn_).max(1.0);
        self.mota = (tp - fp - idsw) / (tp + fn_).max(1.0);
        self.motp = self.motp_sum / tp.max(1.0);
        self.smota = (self.motp_sum - fp - idsw) / (tp + fn_).max(1.0);
        self.f1 = tp / (tp + 0.5 * fn_ + 0.5 * fp).max(1.0);
        self.fp_per_frame = fp / (self.frames as f64).max(1.0);
        let safe_log_idsw = if self.idsw > 0 { idsw.log10() } else { idsw };
        self.motal = (tp - fp - safe_log_idsw) / (tp + fn_).max(1.0);
        self
    }

    /// Combines sequences as TrackEval does: sums of counts (and `MOTP_sum`), then the scores recomputed.
    pub fn combine<'a>(all: impl IntoIterator<Item = &'a Clear>) -> Clear {
        let mut r = Clear::default();
        for c in all {
            r.tp += c.tp;
            r.fn_ += c.fn_;
            r.fp += c.fp;
            r.idsw += c.idsw;
            r.mt += c.mt;
            r.pt += c.pt;
            r.ml += c.ml;
            r.frag += c.frag;
            r.frames += c.frames;
            r.motp_sum += c.motp_sum;
        }
        r.finish()
    }
}
