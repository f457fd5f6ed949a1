//! Tracklets: runs of detections linked frame to frame by predicted-box IoU with a high threshold
//! (reference section 6.2). A tracklet ends at its first missed frame.

use tnt_mot::BBox;

use crate::config::{Matcher, TrackerConfig};
use crate::detections::Det;
use crate::motion::MotionModel;

/// A tracklet: consecutive frames `start..=end`, one box each.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracklet {
    /// First frame.
    pub start: u32,
    /// Boxes of frames `start, start+1, ...`.
    pub boxes: Vec<BBox>,
    /// Detection scores, per frame.
    pub scores: Vec<f64>,
    /// Source detection index, per frame (for appearance embeddings).
    pub sources: Vec<usize>,
}

impl Tracklet {
    /// Last frame.
    pub fn end(&self) -> u32 {
        self.start + self.boxes.len() as u32 - 1
    }
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.boxes.len()
    }
    /// Whether it has no frames (never true for generated tracklets).
    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }
    /// The box at `frame`, if covered.
    pub fn at(&self, frame: u32) -> Option<&BBox> {
        frame
            .checked_sub(self.start)
            .and_then(|i| self.boxes.get(i as usize))
    }
    /// Highest detection score.
    pub fn max_score(&self) -> f64 {
        self.scores
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// For tests: `n` boxes from frame `start`, at x `x0 + vx * k` and row `y`, of size `w` x `h`
/// (scores 1, sources 0, 1, ...).
#[cfg(test)]
pub(crate) fn moving(
    start: u32,
    n: usize,
    x0: f64,
    vx: f64,
    (y, w, h): (f64, f64, f64),
) -> Tracklet {
    Tracklet {
        start,
        boxes: (0..n)
            .map(|i| BBox::new(x0 + vx * i as f64, y, w, h))
            .collect(),
        scores: vec![1.0; n],
        sources: (0..n).collect(),
    }
}

/// Matches rows to columns of a row-major score matrix, keeping pairs with score >= `thresh`.
pub fn associate(
    scores: &[f64],
    nr: usize,
    nc: usize,
    thresh: f64,
    matcher: Matcher,
) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    if nr == 0 || nc == 0 {
        return out;
    }
    match matcher {
        Matcher::Greedy => {
            // Global-max greedy: the candidates above the threshold in descending score (ties by
            // position in the matrix), each taken when neither its row nor its column is. This is
            // the repeated whole-matrix arg-max of the original, in O(k log k) for k candidates.
            let mut cand: Vec<(f64, usize)> = scores
                .iter()
                .enumerate()
                .filter(|&(_, &v)| v > f64::NEG_INFINITY && v >= thresh)
                .map(|(i, &v)| (v, i))
                .collect();
            cand.sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            let (mut row_used, mut col_used) = (vec![false; nr], vec![false; nc]);
            for (_, i) in cand {
                let (r, c) = (i / nc, i % nc);
                if !row_used[r] && !col_used[c] {
                    row_used[r] = true;
                    col_used[c] = true;
                    out.push((r, c));
                }
            }
        }
        Matcher::Hungarian => {
            let cost: Vec<f64> = scores
                .iter()
                .map(|&v| if v >= thresh { -v } else { 0.0 })
                .collect();
            if let Ok((rows, cols)) = lsap::solve(nr, nc, &cost, false) {
                for (r, c) in rows.into_iter().zip(cols) {
                    if scores[r * nc + c] >= thresh {
                        out.push((r, c));
                    }
                }
            }
        }
    }
    out.sort_unstable();
    out
}

/// Drops the matches whose IoU is below `cfg.iou_sure` while another pairing of the same track or
/// detection reaches `cfg.contest_iou` (a weak match in a crowd ends the tracklet instead).
fn drop_contested(
    matches: &mut Vec<(usize, usize)>,
    scores: &[f64],
    nc: usize,
    cfg: &TrackerConfig,
) {
    if cfg.iou_sure <= cfg.iou_thresh || nc == 0 {
        return;
    }
    let nr = scores.len() / nc;
    matches.retain(|&(r, c)| {
        if scores[r * nc + c] >= cfg.iou_sure {
            return true;
        }
        let row = (0..nc).filter(|&j| j != c).map(|j| scores[r * nc + j]);
        let col = (0..nr).filter(|&i| i != r).map(|i| scores[i * nc + c]);
        row.chain(col).all(|v| v < cfg.contest_iou)
    });
}

/// Appearance lookup for association: cosine similarity of two detections' embeddings, if any.
pub trait AppearanceSim: Sync {
    /// Cosine similarity of detections `a` and `b` (indices into the detection file), or None.
    fn similarity(&self, a: usize, b: usize) -> Option<f64>;
}

/// No appearance: association by motion and IoU alone.
pub struct NoAppearance;

impl AppearanceSim for NoAppearance {
    fn similarity(&self, _: usize, _: usize) -> Option<f64> {
        None
    }
}

/// Links filtered detections (grouped by frame via `off`, frames `1..=len`) into tracklets.
pub fn generate(
    dets: &[Det],
    off: &[usize],
    len: u32,
    motion: &dyn MotionModel,
    appearance: &dyn AppearanceSim,
    cfg: &TrackerConfig,
) -> Vec<Tracklet> {
    let mut done: Vec<Tracklet> = Vec::new();
    let mut active: Vec<Tracklet> = Vec::new();
    let (mut scores, mut preds, mut next) = (Vec::new(), Vec::new(), Vec::new());
    let (mut taken, mut det_of) = (Vec::new(), Vec::new());
    for f in 1..=len {
        let cur = &dets[off[f as usize]..off[f as usize + 1]];
        preds.clear();
        preds.extend(active.iter().map(|t| motion.predict(&t.boxes, f - 1)));
        scores.clear();
        for (ti, p) in preds.iter().enumerate() {
            let last = *active[ti].sources.last().unwrap_or(&0);
            for d in cur {
                let mut s = p.iou(&d.bbox);
                if s > 0.0 && cfg.appearance_gate > 0.0 {
                    if let Some(sim) = appearance.similarity(last, d.source) {
                        if sim < cfg.appearance_gate {
                            s = 0.0;
                        }
                    }
                }
                scores.push(s);
            }
        }
        let mut matches = associate(
            &scores,
            active.len(),
            cur.len(),
            cfg.iou_thresh,
            cfg.matcher,
        );
        drop_contested(&mut matches, &scores, cur.len(), cfg);
        taken.clear();
        taken.resize(cur.len(), false);
        // The detection each active tracklet continues with, if any.
        det_of.clear();
        det_of.resize(active.len(), None);
        for &(ti, di) in &matches {
            det_of[ti] = Some(di);
            taken[di] = true;
        }
        for (ti, mut t) in active.drain(..).enumerate() {
            if let Some(di) = det_of[ti] {
                let d = &cur[di];
                t.boxes.push(d.bbox);
                t.scores.push(d.score);
                t.sources.push(d.source);
                next.push(t);
            } else {
                done.push(t);
            }
        }
        for (di, d) in cur.iter().enumerate() {
            if !taken[di] {
                next.push(Tracklet {
                    start: f,
                    boxes: vec![d.bbox],
                    scores: vec![d.score],
                    sources: vec![d.source],
                });
            }
        }
        std::mem::swap(&mut active, &mut next);
    }
    done.extend(active);
    done.retain(|t| t.len() >= cfg.min_len || t.max_score() >= cfg.min_len_score);
    done.sort_by(|a, b| (a.start, a.end(), a.sources[0]).cmp(&(b.start, b.end(), b.sources[0])));
    done
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::ConstantVelocity;

    fn det(frame: u32, x: f64, src: usize) -> Det {
        Det {
            frame,
            bbox: BBox::new(x, 10.0, 20.0, 40.0),
            score: 0.9,
            source: src,
        }
    }

    /// Tracklets by constant velocity over 5 frames, without appearance.
    fn by_velocity(dets: &[Det], off: &[usize], len: u32, cfg: &TrackerConfig) -> Vec<Tracklet> {
        generate(
            dets,
            off,
            len,
            &ConstantVelocity { frames: 5 },
            &NoAppearance,
            cfg,
        )
    }

    #[test]
    fn links_moving_boxes_and_breaks_at_a_miss() {
        // Object A moves right 5 px/frame over frames 1..=6 but is missed at frame 4;
        // object B is static over frames 1..=6.
        let mut dets = Vec::new();
        let mut off = vec![0; 8];
        let mut src = 0;
        for f in 1..=6u32 {
            off[f as usize] = dets.len();
            if f != 4 {
                dets.push(det(f, 5.0 * f as f64, src));
                src += 1;
            }
            dets.push(det(f, 300.0, src));
            src += 1;
        }
        off[7] = dets.len();
        let cfg = TrackerConfig {
            min_len: 1,
            ..Default::default()
        };
        let t = by_velocity(&dets, &off, 6, &cfg);
        let spans: Vec<(u32, u32)> = t.iter().map(|t| (t.start, t.end())).collect();
        assert_eq!(spans, vec![(1, 3), (1, 6), (5, 6)]);
        let cfg5 = TrackerConfig::default();
        let t = by_velocity(&dets, &off, 6, &cfg5);
        assert_eq!(
            t.len(),
            1,
            "short tracklets below 5 frames with score < 1 are dropped"
        );
    }

    #[test]
    fn weak_matches_end_only_when_contested() {
        // Frame 1: one 20 px wide box at x=0. Frame 2: its detection shifted by 5 px (IoU 0.6:
        // weak) and, in the contested case, a second detection at x=-12 (IoU 0.25 with the track).
        let run = |contested: bool| {
            let mut dets = vec![det(1, 0.0, 0), det(2, 5.0, 1)];
            if contested {
                dets.push(det(2, -12.0, 2));
            }
            let off = vec![0, 0, 1, dets.len()];
            let cfg = TrackerConfig {
                min_len: 1,
                iou_thresh: 0.4,
                iou_sure: 0.65,
                contest_iou: 0.1,
                ..Default::default()
            };
            let t = by_velocity(&dets, &off, 2, &cfg);
            t.iter().map(|t| t.len()).max().unwrap()
        };
        assert_eq!(run(false), 2, "an uncontested weak match is kept");
        assert_eq!(run(true), 1, "a contested weak match ends the tracklet");
    }

    /// The original's greedy: repeated arg-max over the whole matrix (first index on ties).
    fn greedy_by_scan(scores: &[f64], nr: usize, nc: usize, thresh: f64) -> Vec<(usize, usize)> {
        let (mut s, mut out) = (scores.to_vec(), Vec::new());
        loop {
            let (mut best, mut bi) = (f64::NEG_INFINITY, usize::MAX);
            for (i, &v) in s.iter().enumerate() {
                if v > best {
                    (best, bi) = (v, i);
                }
            }
            if bi == usize::MAX || best < thresh {
                break;
            }
            let (r, c) = (bi / nc, bi % nc);
            out.push((r, c));
            (0..nc).for_each(|j| s[r * nc + j] = f64::NEG_INFINITY);
            (0..nr).for_each(|i| s[i * nc + c] = f64::NEG_INFINITY);
        }
        out.sort_unstable();
        out
    }

    proptest::proptest! {
        #[test]
        fn greedy_equals_the_whole_matrix_scan(
            nr in 1usize..9,
            nc in 1usize..9,
            // Coarse values, so that ties are common.
            cells in proptest::collection::vec(0u8..6, 64),
            thresh in 0u8..6,
        ) {
            let s: Vec<f64> = cells[..nr * nc].iter().map(|&v| v as f64 / 5.0).collect();
            let t = thresh as f64 / 5.0;
            proptest::prop_assert_eq!(
                associate(&s, nr, nc, t, Matcher::Greedy),
                greedy_by_scan(&s, nr, nc, t)
            );
        }
    }

    #[test]
    fn greedy_and_hungarian() {
        // Greedy takes 0.9 first; Hungarian maximises the total.
        let s = [0.9, 0.8, 0.85, 0.0];
        assert_eq!(associate(&s, 2, 2, 0.5, Matcher::Greedy), vec![(0, 0)]);
        assert_eq!(
            associate(&s, 2, 2, 0.5, Matcher::Hungarian),
            vec![(0, 1), (1, 0)]
        );
    }
}
