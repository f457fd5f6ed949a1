//! Where the IDF1 is lost, box by box (`tnt eval --breakdown`): every gt box and every tracker
//! box of a sequence falls in one class, with the IDF1 matching and CLEAR's per-frame matches as
//! the metrics compute them. The gt classes sum to GT_Dets and the tracker classes to Dets; the
//! identity-true class of each side is the IDTP, so the other classes split the IDFN and the IDFP.

use super::clear::StepMatches;
use super::identity::{assigned, THRESHOLD};
use super::preprocess::SeqData;
use super::timeline::{box_state, BoxState};

/// A missed gt box this many frames or fewer before its tracker identity's first box (or after
/// its last) counts as near that start (or end).
pub const NEAR_FRAMES: u32 = 15;

/// What happened to a gt box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GtClass {
    /// Covered (IoU >= 0.5) by the tracker identity the IDF1 matching gives its gt identity: an IDTP.
    IdTrue,
    /// Matched by CLEAR, in its frame, to a box of another tracker identity.
    OtherIdentity,
    /// Missed, and the IDF1 matching gives its gt identity no tracker identity at all.
    NeverTracked,
    /// Missed, at most [`NEAR_FRAMES`] before its tracker identity's first box.
    BeforeStartNear,
    /// Missed, further before its tracker identity's first box.
    BeforeStartFar,
    /// Missed, at most [`NEAR_FRAMES`] after its tracker identity's last box.
    AfterEndNear,
    /// Missed, further after its tracker identity's last box.
    AfterEndFar,
    /// Missed within its tracker identity's span: that identity has no box there, or one off it.
    InsideSpan,
}

impl GtClass {
    /// Every class, in report order.
    pub const ALL: [GtClass; 8] = [
        GtClass::IdTrue,
        GtClass::OtherIdentity,
        GtClass::NeverTracked,
        GtClass::BeforeStartNear,
        GtClass::BeforeStartFar,
        GtClass::AfterEndNear,
        GtClass::AfterEndFar,
        GtClass::InsideSpan,
    ];

    /// Its name in JSON.
    pub fn key(self) -> &'static str {
        match self {
            GtClass::IdTrue => "identity_true",
            GtClass::OtherIdentity => "other_identity",
            GtClass::NeverTracked => "never_tracked",
            GtClass::BeforeStartNear => "before_start_near",
            GtClass::BeforeStartFar => "before_start_far",
            GtClass::AfterEndNear => "after_end_near",
            GtClass::AfterEndFar => "after_end_far",
            GtClass::InsideSpan => "inside_span",
        }
    }

    /// Whether the class holds gt boxes that no tracker box covers (fixing one adds a box).
    pub fn missed(self) -> bool {
        !matches!(self, GtClass::IdTrue | GtClass::OtherIdentity)
    }
}

/// What a tracker box is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackerClass {
    /// Covers the gt box of the gt identity its tracker identity is matched to: an IDTP.
    IdTrue,
    /// Its tracker identity is matched to no gt identity, and CLEAR matches the box to a gt box
    /// (a fragment of someone whose identity went to another tracker identity).
    UnmatchedOnPerson,
    /// Its tracker identity is matched to no gt identity, and the box to no gt box.
    UnmatchedOnNoOne,
    /// Its tracker identity is matched, but CLEAR matches this box to another gt identity's box.
    MatchedOnOther,
    /// Its tracker identity is matched, but the box covers neither that identity nor a CLEAR match.
    MatchedOnNoOne,
}

impl TrackerClass {
    /// Every class, in report order.
    pub const ALL: [TrackerClass; 5] = [
        TrackerClass::IdTrue,
        TrackerClass::UnmatchedOnPerson,
        TrackerClass::UnmatchedOnNoOne,
        TrackerClass::MatchedOnOther,
        TrackerClass::MatchedOnNoOne,
    ];

    /// Its name in JSON.
    pub fn key(self) -> &'static str {
        match self {
            TrackerClass::IdTrue => "identity_true",
            TrackerClass::UnmatchedOnPerson => "unmatched_identity_on_person",
            TrackerClass::UnmatchedOnNoOne => "unmatched_identity_on_no_one",
            TrackerClass::MatchedOnOther => "matched_identity_on_other_person",
            TrackerClass::MatchedOnNoOne => "matched_identity_on_no_one",
        }
    }
}

/// Box counts per class of one sequence, or of several summed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Breakdown {
    /// Gt boxes per [`GtClass`], in [`GtClass::ALL`] order.
    pub gt: [u64; 8],
    /// Of those, the boxes that a detection covers (CLEAR's one-to-one match of the detections,
    /// IoU >= 0.5), when detections were given.
    pub detected: Option<[u64; 8]>,
    /// Tracker boxes per [`TrackerClass`], in [`TrackerClass::ALL`] order.
    pub tracker: [u64; 5],
}

impl Breakdown {
    /// Classifies every box of `d`. `covered`, if given, says for each gt box of `d` (in timestep
    /// order, then file order) whether a detection covers it ([`Breakdown::covered`]).
    pub fn eval(d: &SeqData, covered: Option<&[bool]>) -> Breakdown {
        let to_trk = assigned(d);
        let mut to_gt = vec![None; d.num_tracker_ids];
        for (g, t) in to_trk.iter().enumerate() {
            if let Some(t) = *t {
                to_gt[t as usize] = Some(g as u32);
            }
        }
        // Each tracker identity's first and last timestep.
        let mut span = vec![(u32::MAX, 0u32); d.num_tracker_ids];
        let mut buf = Vec::new();
        for t in 0..d.num_timesteps {
            for &j in d.timestep(t, &mut buf).trk_ids {
                let s = &mut span[j as usize];
                *s = (s.0.min(t as u32), s.1.max(t as u32));
            }
        }
        let clear = StepMatches::of(d);
        let mut out = Breakdown {
            detected: covered.map(|_| [0; 8]),
            ..Breakdown::default()
        };
        let mut k = 0;
        for t in 0..d.num_timesteps {
            let ts = d.timestep(t, &mut buf);
            let m = ts.trk_ids.len();
            let matched = clear.at(t);
            for (i, &gi) in ts.gt_ids.iter().enumerate() {
                let own = to_trk[gi as usize];
                let class = match box_state(&ts, i, own, matched) {
                    BoxState::True => GtClass::IdTrue,
                    BoxState::Other => GtClass::OtherIdentity,
                    BoxState::Missed => match own.map(|a| span[a as usize]) {
                        None => GtClass::NeverTracked,
                        Some((s0, _)) if (t as u32) < s0 => {
                            if s0 - t as u32 <= NEAR_FRAMES {
                                GtClass::BeforeStartNear
                            } else {
                                GtClass::BeforeStartFar
                            }
                        }
                        Some((_, s1)) if t as u32 > s1 => {
                            if t as u32 - s1 <= NEAR_FRAMES {
                                GtClass::AfterEndNear
                            } else {
                                GtClass::AfterEndFar
                            }
                        }
                        Some(_) => GtClass::InsideSpan,
                    },
                };
                let at = class as usize;
                out.gt[at] += 1;
                if let (Some(n), Some(cov)) = (out.detected.as_mut(), covered) {
                    n[at] += u64::from(cov.get(k).copied().unwrap_or(false));
                }
                k += 1;
            }
            for (j, &tj) in ts.trk_ids.iter().enumerate() {
                let on_person = matched.iter().any(|&(_, mt)| mt == tj);
                let class = match to_gt[tj as usize] {
                    Some(g) => {
                        let own = ts
                            .gt_ids
                            .iter()
                            .enumerate()
                            .any(|(i, &gi)| gi == g && ts.sim[i * m + j] >= THRESHOLD);
                        if own {
                            TrackerClass::IdTrue
                        } else if on_person {
                            TrackerClass::MatchedOnOther
                        } else {
                            TrackerClass::MatchedOnNoOne
                        }
                    }
                    None if on_person => TrackerClass::UnmatchedOnPerson,
                    None => TrackerClass::UnmatchedOnNoOne,
                };
                out.tracker[class as usize] += 1;
            }
        }
        out
    }

    /// For each gt box of `dets` (preprocessed with detections in the tracker's place, each with
    /// its own id), in timestep order and then file order, whether CLEAR matches a detection to it.
    pub fn covered(dets: &SeqData) -> Vec<bool> {
        let clear = StepMatches::of(dets);
        let mut out = Vec::with_capacity(dets.num_gt_dets);
        let mut buf = Vec::new();
        for t in 0..dets.num_timesteps {
            let matched = clear.at(t);
            for &gi in dets.timestep(t, &mut buf).gt_ids {
                out.push(matched.iter().any(|&(mg, _)| mg == gi));
            }
        }
        out
    }

    /// How many gt boxes are in `class`.
    pub fn gt_count(&self, class: GtClass) -> u64 {
        self.gt[class as usize]
    }

    /// How many tracker boxes are in `class`.
    pub fn tracker_count(&self, class: TrackerClass) -> u64 {
        self.tracker[class as usize]
    }

    /// Sums sequences; the detected counts only if every sequence has them.
    pub fn combine<'a>(all: impl IntoIterator<Item = &'a Breakdown>) -> Breakdown {
        let mut r = Breakdown {
            detected: Some([0; 8]),
            ..Breakdown::default()
        };
        for b in all {
            r.gt.iter_mut().zip(b.gt).for_each(|(a, v)| *a += v);
            r.tracker
                .iter_mut()
                .zip(b.tracker)
                .for_each(|(a, v)| *a += v);
            r.detected = match (r.detected, b.detected) {
                (Some(mut a), Some(v)) => {
                    a.iter_mut().zip(v).for_each(|(a, v)| *a += v);
                    Some(a)
                }
                _ => None,
            };
        }
        r
    }

    /// The IDF1 if the gt boxes of `class` were all identity-true: a missed box gets a tracker
    /// box of its own, one under another identity keeps its box. (IDTP, gt and tracker boxes
    /// from the counts.)
    pub fn idf1_if_fixed(&self, class: GtClass) -> f64 {
        if class == GtClass::IdTrue {
            return self.idf1();
        }
        let (tp, g, p) = self.totals();
        let n = self.gt_count(class) as f64;
        let added = if class.missed() { n } else { 0.0 };
        2.0 * (tp + n) / (g + p + added).max(1.0)
    }

    /// The IDF1 if the tracker boxes of `class` were removed.
    pub fn idf1_if_removed(&self, class: TrackerClass) -> f64 {
        let (tp, g, p) = self.totals();
        if class == TrackerClass::IdTrue {
            return self.idf1();
        }
        2.0 * tp / (g + p - self.tracker_count(class) as f64).max(1.0)
    }

    /// The IDF1 from the counts (the same as the Identity metric's).
    pub fn idf1(&self) -> f64 {
        let (tp, g, p) = self.totals();
        2.0 * tp / (g + p).max(1.0)
    }

    /// (IDTP, gt boxes, tracker boxes).
    fn totals(&self) -> (f64, f64, f64) {
        (
            self.gt_count(GtClass::IdTrue) as f64,
            self.gt.iter().sum::<u64>() as f64,
            self.tracker.iter().sum::<u64>() as f64,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::preprocess::tests::{gt, trk};
    use crate::metrics::{preprocess, Benchmark, Identity};

    #[test]
    fn every_box_in_its_class() {
        // gt 1 at x = 0 over frames 1..=40; gt 2 at x = 100 over frames 1..=3; gt 3 at x = 200 in
        // frame 5, which no tracker box covers.
        let mut g: Vec<_> = (1..=40).map(|f| gt(f, 1, 0.0)).collect();
        g.extend((1..=3).map(|f| gt(f, 2, 100.0)));
        g.push(gt(5, 3, 200.0));
        // Tracker 7 covers gt 1 in frames 20..=30, but for frame 23 (50 px off). Tracker 8 covers
        // gt 2 in frames 1..=3, gt 1 in frame 4, and no one in frame 6. Tracker 9 covers gt 1 in
        // frames 10 and 11, and no one in frame 12.
        let mut t: Vec<_> = (20..=30)
            .map(|f| trk(f, 7, if f == 23 { 50.0 } else { 0.0 }))
            .collect();
        t.extend((1..=3).map(|f| trk(f, 8, 100.0)));
        t.extend([trk(4, 8, 0.0), trk(6, 8, 300.0)]);
        t.extend([trk(10, 9, 0.0), trk(11, 9, 0.0), trk(12, 9, 400.0)]);
        g.sort_by_key(|r| r.frame);
        t.sort_by_key(|r| r.frame);
        let d = preprocess(&g, &t, 40, Benchmark::Mot15).unwrap();
        let b = Breakdown::eval(&d, None);
        let id = Identity::eval(&d);
        use GtClass as G;
        use TrackerClass as T;
        // The matching gives gt 1 tracker 7 (10 boxes) and gt 2 tracker 8 (3 boxes).
        assert_eq!(b.gt_count(G::IdTrue), 13);
        assert_eq!(b.gt_count(G::IdTrue) as i64, id.idtp);
        // gt 1 in frame 4 (tracker 8), 10 and 11 (tracker 9).
        assert_eq!(b.gt_count(G::OtherIdentity), 3);
        assert_eq!(b.gt_count(G::NeverTracked), 1);
        // gt 1 before tracker 7's first box (frame 20): frames 5..=19 but 10 and 11 within 15
        // frames, frames 1..=3 further; after its last (frame 30), frames 31..=40, all near.
        assert_eq!(b.gt_count(G::BeforeStartNear), 13);
        assert_eq!(b.gt_count(G::BeforeStartFar), 3);
        assert_eq!(b.gt_count(G::AfterEndNear), 10);
        assert_eq!(b.gt_count(G::AfterEndFar), 0);
        assert_eq!(b.gt_count(G::InsideSpan), 1, "frame 23");
        assert_eq!(b.gt.iter().sum::<u64>(), g.len() as u64);
        // The identity timeline draws the same classes, missed ones together.
        let tl = crate::metrics::timeline::Timeline::eval(&d);
        use crate::metrics::timeline::BoxState;
        assert_eq!(
            tl.count(BoxState::Other) as u64,
            b.gt_count(G::OtherIdentity)
        );
        let missed: u64 = GtClass::ALL
            .iter()
            .filter(|c| c.missed())
            .map(|&c| b.gt_count(c))
            .sum();
        assert_eq!(tl.count(BoxState::Missed) as u64, missed);
        // Tracker 7: 10 true, 1 on no one; tracker 8: 3 true, 1 on gt 1, 1 on no one; tracker 9
        // (matched to no gt identity): 2 on gt 1, 1 on no one.
        assert_eq!(b.tracker, [13, 2, 1, 1, 2]);
        assert_eq!(b.tracker_count(T::IdTrue) as i64, id.idtp);
        assert_eq!(b.tracker.iter().sum::<u64>(), t.len() as u64);
        assert!((b.idf1() - id.idf1).abs() < 1e-12);
        // Fixing the boxes under other identities keeps the box count; fixing missed ones adds.
        let n = (g.len() + t.len()) as f64;
        assert!((b.idf1_if_fixed(G::OtherIdentity) - 2.0 * 16.0 / n).abs() < 1e-12);
        assert!((b.idf1_if_fixed(G::AfterEndNear) - 2.0 * 23.0 / (n + 10.0)).abs() < 1e-12);
        assert!((b.idf1_if_removed(T::UnmatchedOnPerson) - 2.0 * 13.0 / (n - 2.0)).abs() < 1e-12);
    }

    #[test]
    fn detections_cover_the_boxes_they_match() {
        let g = vec![gt(1, 1, 0.0), gt(1, 2, 100.0), gt(2, 1, 0.0)];
        // A detection on gt 1 in frame 1, and one on no one in frame 2.
        let dets = vec![trk(1, 1, 1.0), trk(2, 2, 500.0)];
        let cov = Breakdown::covered(&preprocess(&g, &dets, 2, Benchmark::Mot15).unwrap());
        assert_eq!(cov, [true, false, false]);
        // With no tracker boxes every gt box is never tracked; one of the three is detected.
        let d = preprocess(&g, &[], 2, Benchmark::Mot15).unwrap();
        let b = Breakdown::eval(&d, Some(&cov));
        assert_eq!(b.gt_count(GtClass::NeverTracked), 3);
        assert_eq!(b.detected.unwrap()[GtClass::NeverTracked as usize], 1);
        let all = Breakdown::combine([&b, &b]);
        assert_eq!(all.gt_count(GtClass::NeverTracked), 6);
        assert_eq!(all.detected.unwrap()[GtClass::NeverTracked as usize], 2);
        let some = Breakdown::combine([&b, &Breakdown::eval(&d, None)]);
        assert_eq!(
            some.detected, None,
            "detected counts only when every sequence has them"
        );
    }
}
