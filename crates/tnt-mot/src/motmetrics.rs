//! py-motmetrics' MOTChallenge evaluation (`motmetrics.apps.eval_motchallenge`, version 1.4.0),
//! for numbers comparable with that tool's: its loading, its frame-by-frame CLEAR MOT event
//! accumulator (matches carried over, then scipy's assignment), and its metrics. It differs from
//! TrackEval's protocol ([`crate::eval`]): no distractor preprocessing (every tracker box counts),
//! ground truth rows kept by column 7 >= 1 whatever their class, and its own identity-switch and
//! fragmentation rules.

use std::collections::{HashMap, HashSet};

use crate::metrics::assign::max_matched;
use crate::metrics::numpy::pairwise_sum_numpy1;
use crate::records::{BBox, GtRecord, TrackRecord};

/// The counts of one sequence (or several combined), from which every metric follows.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MmCounts {
    /// Frames with a ground-truth or tracker box.
    pub num_frames: i64,
    /// Ground-truth identities.
    pub num_unique_objects: i64,
    /// MATCH events (carried over or assigned without an identity switch).
    pub num_matches: i64,
    /// SWITCH events: an object assigned another hypothesis than the last one.
    pub num_switches: i64,
    /// TRANSFER events: a hypothesis assigned another object than the last one.
    pub num_transfer: i64,
    /// ASCEND events: a switch to a hypothesis never matched before.
    pub num_ascend: i64,
    /// MIGRATE events: a transfer to an object never matched before.
    pub num_migrate: i64,
    /// Tracker boxes matched to nothing.
    pub num_false_positives: i64,
    /// Ground-truth boxes matched to nothing.
    pub num_misses: i64,
    /// Ground-truth boxes.
    pub num_objects: i64,
    /// Tracker boxes.
    pub num_predictions: i64,
    /// Objects matched in at least 80% of their frames.
    pub mostly_tracked: i64,
    /// Objects matched in 20-80% of their frames.
    pub partially_tracked: i64,
    /// Objects matched in under 20% of their frames.
    pub mostly_lost: i64,
    /// Changes from matched to missed within each object's matched span.
    pub num_fragmentations: i64,
    /// Identity true positives of the global one-to-one identity matching.
    pub idtp: i64,
    /// Identity false negatives.
    pub idfn: i64,
    /// Identity false positives.
    pub idfp: i64,
    /// Summed distance (1 - IoU) of the matches and switches, summed as pandas sums the events'
    /// `D` column (numpy's pairwise order, misses and false positives as zeros); combined, the
    /// sum of each part's MOTP times its detections, as `motp_m` does (numpy 1.x, which
    /// py-motmetrics 1.4.0 needs, sums in runs of 8192).
    pub dist_sum: f64,
}

/// `math_util.quiet_divide`: a ratio that is NaN (0 / 0) or infinite instead of an error.
fn quiet(a: f64, b: f64) -> f64 {
    a / b
}

impl MmCounts {
    /// Matches plus switches.
    pub fn num_detections(&self) -> i64 {
        self.num_matches + self.num_switches
    }
    /// 1 - (misses + switches + false positives) / objects.
    pub fn mota(&self) -> f64 {
        1.0 - quiet(
            (self.num_misses + self.num_switches + self.num_false_positives) as f64,
            self.num_objects as f64,
        )
    }
    /// Mean distance (1 - IoU) of the matched boxes: lower is better, as motmetrics reports it.
    pub fn motp(&self) -> f64 {
        quiet(self.dist_sum, self.num_detections() as f64)
    }
    /// Detections / (detections + false positives).
    pub fn precision(&self) -> f64 {
        let d = self.num_detections() as f64;
        quiet(d, self.num_false_positives as f64 + d)
    }
    /// Detections / objects.
    pub fn recall(&self) -> f64 {
        quiet(self.num_detections() as f64, self.num_objects as f64)
    }
    /// IDTP / (IDTP + IDFP).
    pub fn idp(&self) -> f64 {
        quiet(self.idtp as f64, (self.idtp + self.idfp) as f64)
    }
    /// IDTP / (IDTP + IDFN).
    pub fn idr(&self) -> f64 {
        quiet(self.idtp as f64, (self.idtp + self.idfn) as f64)
    }
    /// 2 IDTP / (objects + predictions).
    pub fn idf1(&self) -> f64 {
        quiet(
            2.0 * self.idtp as f64,
            (self.num_objects + self.num_predictions) as f64,
        )
    }

    /// Sums sequences as `compute_many(..., generate_overall=True)` does (counts added; the
    /// ratios follow from the sums).
    pub fn combine<'a>(all: impl IntoIterator<Item = &'a MmCounts>) -> MmCounts {
        let mut r = MmCounts::default();
        for c in all {
            r.num_frames += c.num_frames;
            r.num_unique_objects += c.num_unique_objects;
            r.num_matches += c.num_matches;
            r.num_switches += c.num_switches;
            r.num_transfer += c.num_transfer;
            r.num_ascend += c.num_ascend;
            r.num_migrate += c.num_migrate;
            r.num_false_positives += c.num_false_positives;
            r.num_misses += c.num_misses;
            r.num_objects += c.num_objects;
            r.num_predictions += c.num_predictions;
            r.mostly_tracked += c.mostly_tracked;
            r.partially_tracked += c.partially_tracked;
            r.mostly_lost += c.mostly_lost;
            r.num_fragmentations += c.num_fragmentations;
            r.idtp += c.idtp;
            r.idfn += c.idfn;
            r.idfp += c.idfp;
            r.dist_sum += c.motp() * c.num_detections() as f64;
        }
        r
    }

    /// Every reported value in motmetrics' names (its MOTChallenge metrics, then the counts behind
    /// them), as (name, value, is a count).
    pub fn summary(&self) -> Vec<(&'static str, f64, bool)> {
        vec![
            ("idf1", self.idf1(), false),
            ("idp", self.idp(), false),
            ("idr", self.idr(), false),
            ("recall", self.recall(), false),
            ("precision", self.precision(), false),
            ("num_unique_objects", self.num_unique_objects as f64, true),
            ("mostly_tracked", self.mostly_tracked as f64, true),
            ("partially_tracked", self.partially_tracked as f64, true),
            ("mostly_lost", self.mostly_lost as f64, true),
            ("num_false_positives", self.num_false_positives as f64, true),
            ("num_misses", self.num_misses as f64, true),
            ("num_switches", self.num_switches as f64, true),
            ("num_fragmentations", self.num_fragmentations as f64, true),
            ("mota", self.mota(), false),
            ("motp", self.motp(), false),
            ("num_transfer", self.num_transfer as f64, true),
            ("num_ascend", self.num_ascend as f64, true),
            ("num_migrate", self.num_migrate as f64, true),
            ("num_frames", self.num_frames as f64, true),
            ("num_matches", self.num_matches as f64, true),
            ("num_detections", self.num_detections() as f64, true),
            ("num_objects", self.num_objects as f64, true),
            ("num_predictions", self.num_predictions as f64, true),
            ("idtp", self.idtp as f64, true),
            ("idfn", self.idfn as f64, true),
            ("idfp", self.idfp as f64, true),
        ]
    }
}

/// `distances.iou_matrix(..., max_iou=0.5)` for one pair, with motmetrics' arithmetic: the
/// distance 1 - IoU, or `None` (do not pair) above 0.5. Boxes are shifted by -1 as its loader does.
fn distance(a: &BBox, b: &BBox) -> Option<f64> {
    let (ax, ay) = (a.x - 1.0, a.y - 1.0);
    let (bx, by) = (b.x - 1.0, b.y - 1.0);
    let (ax2, ay2, bx2, by2) = (ax + a.w, ay + a.h, bx + b.w, by + b.h);
    let iw = (ax2.min(bx2) - ax.max(bx)).max(0.0);
    let ih = (ay2.min(by2) - ay.max(by)).max(0.0);
    let i = iw * ih;
    let av = (ax2 - ax).max(0.0) * (ay2 - ay).max(0.0);
    let bv = (bx2 - bx).max(0.0) * (by2 - by).max(0.0);
    let iou = if i == 0.0 { 0.0 } else { i / (av + bv - i) };
    let d = 1.0 - iou;
    // np.where(dist > 0.5, nan, dist): NaN stays NaN and is never paired.
    (d.is_finite() && d <= 0.5).then_some(d)
}

/// What happened to an object in one frame.
#[derive(Clone, Copy, PartialEq)]
enum State {
    Matched,
    Missed,
}

/// `MOTAccumulator`'s state between frames.
#[derive(Default)]
struct Accumulator {
    /// Object -> its last hypothesis (`m`).
    m: HashMap<i64, i64>,
    /// Hypothesis -> its last object (`res_m`).
    res_m: HashMap<i64, i64>,
    /// Objects matched at least once (`last_match`).
    last_match: HashSet<i64>,
    /// Hypotheses matched at least once (`hypHistory`).
    hyp_history: HashSet<i64>,
    /// Per object, its state in every frame it appears in, in frame order.
    states: HashMap<i64, Vec<State>>,
    /// Objects in order of first appearance (for a deterministic pass over `states`).
    order: Vec<i64>,
    /// Frames in which each (object, hypothesis) pair can be matched (identity matching).
    pairs: HashMap<(i64, i64), u32>,
    /// The `D` column of the events that count (MATCH, SWITCH, MISS and FP), NaN as 0, in order.
    dists: Vec<f64>,
    counts: MmCounts,
}

impl Accumulator {
    /// `MOTAccumulator.update` for one frame: objects `oids`, hypotheses `hids` (file order) and
    /// their `dist` (row-major, `None` = do not pair).
    fn update(&mut self, oids: &[i64], hids: &[i64], dist: &mut [Option<f64>]) {
        let (no, nh) = (oids.len(), hids.len());
        let mut o_done = vec![false; no];
        let mut h_done = vec![false; nh];
        for (k, d) in dist.iter().enumerate() {
            if d.is_some() {
                *self.pairs.entry((oids[k / nh], hids[k % nh])).or_insert(0) += 1;
            }
        }
        if no > 0 && nh > 0 {
            // 1. Carry established pairs over.
            for i in 0..no {
                let Some(&hprev) = self.m.get(&oids[i]) else {
                    continue;
                };
                let Some(j) = (0..nh).find(|&j| !h_done[j] && hids[j] == hprev) else {
                    continue;
                };
                if let Some(d) = dist[i * nh + j] {
                    o_done[i] = true;
                    h_done[j] = true;
                    self.last_match.insert(oids[i]);
                    self.hyp_history.insert(hids[j]);
                    self.count_match(d, false);
                }
            }
            // 2. Assign the rest by least distance (scipy, with motmetrics' stand-in for NaN).
            for (k, d) in dist.iter_mut().enumerate() {
                if o_done[k / nh] || h_done[k % nh] {
                    *d = None;
                }
            }
            let (rows, cols) = assign(no, nh, dist);
            for (i, j) in rows.into_iter().zip(cols) {
                let Some(d) = dist[i * nh + j] else {
                    continue;
                };
                let (o, h) = (oids[i], hids[j]);
                let switch = self.m.get(&o).is_some_and(|&p| p != h);
                if switch && !self.hyp_history.contains(&h) {
                    self.counts.num_ascend += 1;
                }
                if self.res_m.get(&h).is_some_and(|&p| p != o) {
                    if !self.last_match.contains(&o) {
                        self.counts.num_migrate += 1;
                    }
                    self.counts.num_transfer += 1;
                }
                self.hyp_history.insert(h);
                self.last_match.insert(o);
                self.count_match(d, switch);
                o_done[i] = true;
                h_done[j] = true;
                self.m.insert(o, h);
                self.res_m.insert(h, o);
            }
        }
        // 3. and 4. Misses and false positives (their events' distances are NaN, summed as 0);
        // every object's state in this frame.
        let mut unmatched = h_done.iter().filter(|d| !**d).count();
        self.counts.num_false_positives += unmatched as i64;
        for (i, &o) in oids.iter().enumerate() {
            let state = if o_done[i] {
                State::Matched
            } else {
                self.counts.num_misses += 1;
                unmatched += 1;
                State::Missed
            };
            self.states
                .entry(o)
                .or_insert_with(|| {
                    self.order.push(o);
                    Vec::new()
                })
                .push(state);
        }
        self.dists.extend(std::iter::repeat_n(0.0, unmatched));
        self.counts.num_objects += no as i64;
        self.counts.num_predictions += nh as i64;
        self.counts.num_frames += 1;
    }

    /// Counts a MATCH or SWITCH event at distance `d`.
    fn count_match(&mut self, d: f64, switch: bool) {
        if switch {
            self.counts.num_switches += 1;
        } else {
            self.counts.num_matches += 1;
        }
        self.dists.push(d);
    }

    /// The per-object metrics and the identity matching, once every frame is in.
    fn finish(mut self) -> MmCounts {
        let c = &mut self.counts;
        c.dist_sum = pairwise_sum_numpy1(&self.dists);
        c.num_unique_objects = self.order.len() as i64;
        for o in &self.order {
            let s = &self.states[o];
            let tracked = s.iter().filter(|x| **x == State::Matched).count();
            let ratio = tracked as f64 / s.len() as f64;
            if ratio >= 0.8 {
                c.mostly_tracked += 1;
            } else if ratio >= 0.2 {
                c.partially_tracked += 1;
            } else {
                c.mostly_lost += 1;
            }
            if let (Some(a), Some(b)) = (
                s.iter().position(|x| *x == State::Matched),
                s.iter().rposition(|x| *x == State::Matched),
            ) {
                c.num_fragmentations += s[a..=b]
                    .windows(2)
                    .filter(|w| w[0] == State::Matched && w[1] == State::Missed)
                    .count() as i64;
            }
        }
        let mut pairs: Vec<((i64, i64), u32)> = self.pairs.into_iter().collect();
        pairs.sort_unstable();
        let mut o_idx: HashMap<i64, usize> = HashMap::new();
        let mut h_idx: HashMap<i64, usize> = HashMap::new();
        let ends: Vec<(usize, usize)> = pairs
            .iter()
            .map(|((o, h), _)| {
                let n = o_idx.len();
                let a = *o_idx.entry(*o).or_insert(n);
                let n = h_idx.len();
                let b = *h_idx.entry(*h).or_insert(n);
                (a, b)
            })
            .collect();
        let weight: Vec<f64> = pairs.iter().map(|(_, n)| f64::from(*n)).collect();
        let m = max_matched(o_idx.len(), h_idx.len(), &ends, &weight) as i64;
        c.idtp = m;
        c.idfn = c.num_objects - m;
        c.idfp = c.num_predictions - m;
        self.counts
    }
}

/// `lap.linear_sum_assignment` with scipy: missing pairs get the large finite cost of
/// `add_expensive_edges`, and pairs that are missing are dropped from the answer by the caller.
fn assign(no: usize, nh: usize, dist: &[Option<f64>]) -> (Vec<usize>, Vec<usize>) {
    let c = dist.iter().flatten().fold(None, |m: Option<f64>, d| {
        Some(m.map_or(d.abs(), |m| m.max(d.abs())))
    });
    let cost: Vec<f64> = match c {
        None => vec![0.0; no * nh],
        Some(c) => {
            let large = 2.0 * no.min(nh) as f64 * (c + 1.0) + 1.0;
            dist.iter().map(|d| d.unwrap_or(large)).collect()
        }
    };
    lsap::solve(no, nh, &cost, false).unwrap_or_default()
}

/// Evaluates one sequence as `eval_motchallenge` does: ground-truth rows whose column 7 is >= 1
/// (`mark`, any class), tracker rows whose confidence is >= -1, every frame that holds either.
pub fn eval_sequence(gt: &[GtRecord], tracks: &[TrackRecord]) -> MmCounts {
    let mut g: Vec<&GtRecord> = gt.iter().filter(|r| r.mark >= 1.0).collect();
    let mut t: Vec<&TrackRecord> = tracks.iter().filter(|r| r.score >= -1.0).collect();
    g.sort_by_key(|r| r.frame);
    t.sort_by_key(|r| r.frame);
    let mut acc = Accumulator::default();
    let (mut gi, mut ti) = (0, 0);
    let mut dist = Vec::new();
    let (mut oids, mut hids) = (Vec::new(), Vec::new());
    while gi < g.len() || ti < t.len() {
        let f = match (g.get(gi), t.get(ti)) {
            (Some(a), Some(b)) => a.frame.min(b.frame),
            (Some(a), None) => a.frame,
            (None, Some(b)) => b.frame,
            (None, None) => break,
        };
        let g0 = gi;
        while gi < g.len() && g[gi].frame == f {
            gi += 1;
        }
        let t0 = ti;
        while ti < t.len() && t[ti].frame == f {
            ti += 1;
        }
        let (fg, ft) = (&g[g0..gi], &t[t0..ti]);
        oids.clear();
        oids.extend(fg.iter().map(|r| r.id));
        hids.clear();
        hids.extend(ft.iter().map(|r| r.id));
        dist.clear();
        for a in fg {
            dist.extend(ft.iter().map(|b| distance(&a.bbox, &b.bbox)));
        }
        acc.update(&oids, &hids, &mut dist);
    }
    acc.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gt(frame: u32, id: i64, x: f64) -> GtRecord {
        GtRecord {
            frame,
            id,
            bbox: BBox::new(x, 0.0, 10.0, 10.0),
            mark: 1.0,
            class: 1,
            visibility: 1.0,
        }
    }

    fn trk(frame: u32, id: i64, x: f64) -> TrackRecord {
        TrackRecord {
            frame,
            id,
            bbox: BBox::new(x, 0.0, 10.0, 10.0),
            score: 1.0,
        }
    }

    #[test]
    fn a_switch_a_transfer_and_a_fragment() {
        // Object 1 is followed by hypothesis 7, missed in frame 3, then taken by hypothesis 8
        // (a switch to a new hypothesis: ascend); hypothesis 7 then takes object 2 (a transfer).
        let g = [
            gt(1, 1, 0.0),
            gt(2, 1, 0.0),
            gt(3, 1, 0.0),
            gt(4, 1, 0.0),
            gt(5, 2, 50.0),
        ];
        let t = [
            trk(1, 7, 0.0),
            trk(2, 7, 1.0),
            trk(3, 9, 30.0),
            trk(4, 8, 0.0),
            trk(5, 7, 50.0),
        ];
        let c = eval_sequence(&g, &t);
        assert_eq!(
            (
                c.num_matches,
                c.num_switches,
                c.num_ascend,
                c.num_transfer,
                c.num_migrate
            ),
            (3, 1, 1, 1, 1)
        );
        assert_eq!((c.num_misses, c.num_false_positives), (1, 1));
        assert_eq!(c.num_fragmentations, 1);
        assert_eq!((c.mostly_tracked, c.partially_tracked), (1, 1));
        assert_eq!((c.num_objects, c.num_predictions, c.num_frames), (5, 5, 5));
        // Identities: the pairs 1-7 (2 frames), 1-8 (1) and 2-7 (1) allow 2 one-to-one matches.
        assert_eq!(c.idtp, 2);
        assert!((c.mota() - (1.0 - 3.0 / 5.0)).abs() < 1e-12);
    }

    #[test]
    fn ground_truth_counts_from_a_mark_of_one() {
        // py-motmetrics loads gt with min_confidence=1: a row marked -1 or 0.5 is dropped (TrackEval
        // would keep the -1), one marked 1 or 2 is kept.
        let mut g: Vec<GtRecord> = [-1.0, 0.5, 1.0, 2.0]
            .iter()
            .enumerate()
            .map(|(k, &m)| GtRecord {
                mark: m,
                ..gt(1, k as i64 + 1, 20.0 * k as f64)
            })
            .collect();
        let c = eval_sequence(&g, &[]);
        assert_eq!((c.num_objects, c.num_misses), (2, 2));
        g.truncate(2);
        assert_eq!(eval_sequence(&g, &[]).num_objects, 0);
    }

    #[test]
    fn overall_motp_is_nan_when_a_sequence_has_no_detections() {
        // `motp_m` adds each part's MOTP times its detections, and 0 / 0 is NaN for the empty part.
        let seen = eval_sequence(&[gt(1, 1, 0.0)], &[trk(1, 5, 1.0)]);
        let empty = eval_sequence(&[gt(1, 1, 0.0)], &[]);
        assert!((seen.motp() - (1.0 - 9.0 / 11.0)).abs() < 1e-12);
        assert!(empty.motp().is_nan());
        assert!(MmCounts::combine([&seen, &empty]).motp().is_nan());
        assert_eq!(MmCounts::combine([&seen, &seen]).motp(), seen.motp());
    }
}
