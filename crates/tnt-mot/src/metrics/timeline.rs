//! The identity timeline of one sequence, what `tnt eval --timeline` draws: for every gt identity,
//! which of its boxes are identity-true (covered at IoU >= 0.5 by the tracker identity that the
//! IDF1 matching gives it, so they are its IDTP), which are covered only under another tracker
//! identity (CLEAR's match of that frame), and which are missed; and where CLEAR counts an
//! identity switch.

use super::clear::StepMatches;
use super::identity::{assigned, THRESHOLD};
use super::preprocess::{SeqData, Timestep};

/// What happened to one gt box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoxState {
    /// Covered by the tracker identity the IDF1 matching gives this gt identity (an IDTP).
    True,
    /// Not that, but matched by CLEAR to another tracker identity in its frame.
    Other,
    /// Neither: no tracker box covers it (or none that CLEAR gives it).
    Missed,
}

/// One gt identity's boxes over time.
#[derive(Debug, Clone, PartialEq)]
pub struct GtTimeline {
    /// Its id in the gt file.
    pub id: i64,
    /// The tracker id (as in the tracker file) the IDF1 matching gives it, if any.
    pub assigned: Option<i64>,
    /// Each of its boxes: timestep (0-based, the first scored frame is 0) and state, in time order.
    pub boxes: Vec<(u32, BoxState)>,
    /// Timesteps at which CLEAR counts an identity switch on it.
    pub switches: Vec<u32>,
}

/// The identity timeline of a preprocessed sequence (see the module's documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Timeline {
    /// Timesteps scored.
    pub frames: usize,
    /// Every gt identity, in order of its first box (then of id).
    pub tracks: Vec<GtTimeline>,
}

impl Timeline {
    /// Builds the timeline of `d` with the IDF1 matching and CLEAR's per-frame matches as
    /// [`super::identity::Identity::eval`] and [`super::clear::Clear::eval`] compute them: the
    /// `True` boxes number exactly the IDTP, and the switches the IDSW.
    pub fn eval(d: &SeqData) -> Timeline {
        let ng = d.num_gt_ids;
        // The IDF1 matching: which tracker identity each gt identity gets.
        let assigned = assigned(d);
        let mut buf = Vec::new();
        // CLEAR's matches, frame by frame.
        let clear = StepMatches::of(d);
        let mut tracks: Vec<GtTimeline> = (0..ng)
            .map(|g| GtTimeline {
                id: d.gt_label(g),
                assigned: assigned[g].map(|t| d.tracker_label(t as usize)),
                boxes: Vec::new(),
                switches: Vec::new(),
            })
            .collect();
        let mut last = vec![None::<u32>; ng];
        for t in 0..d.num_timesteps {
            let ts = d.timestep(t, &mut buf);
            let matched = clear.at(t);
            for &(gi, tj) in matched {
                let g = gi as usize;
                if last[g].is_some_and(|l| l != tj) {
                    tracks[g].switches.push(t as u32);
                }
                last[g] = Some(tj);
            }
            for (i, &gi) in ts.gt_ids.iter().enumerate() {
                let g = gi as usize;
                let state = box_state(&ts, i, assigned[g], matched);
                tracks[g].boxes.push((t as u32, state));
            }
        }
        tracks.sort_by_key(|g| (g.boxes.first().map_or(u32::MAX, |b| b.0), g.id));
        Timeline {
            frames: d.num_timesteps,
            tracks,
        }
    }

    /// How many boxes are in `state`.
    pub fn count(&self, state: BoxState) -> usize {
        self.tracks
            .iter()
            .map(|g| g.boxes.iter().filter(|b| b.1 == state).count())
            .sum()
    }

    /// How many identity switches CLEAR counts.
    pub fn switches(&self) -> usize {
        self.tracks.iter().map(|g| g.switches.len()).sum()
    }
}

/// What happened to gt box `i` of timestep `ts`: identity-true when the tracker identity `own`
/// (the one the IDF1 matching gives its gt identity) covers it, else `Other` when CLEAR's
/// matches of the timestep, `matched` (gt id, tracker id), give it a box, else `Missed`.
pub(crate) fn box_state(
    ts: &Timestep<'_>,
    i: usize,
    own: Option<u32>,
    matched: &[(u32, u32)],
) -> BoxState {
    let m = ts.trk_ids.len();
    let covered = own.is_some_and(|a| {
        ts.trk_ids
            .iter()
            .enumerate()
            .any(|(j, &tj)| tj == a && ts.sim[i * m + j] >= THRESHOLD)
    });
    if covered {
        BoxState::True
    } else if matched.iter().any(|&(mg, _)| mg == ts.gt_ids[i]) {
        BoxState::Other
    } else {
        BoxState::Missed
    }
}

/// What two trackers did to one gt box, the first tracker the baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Change {
    /// Identity-true under both.
    Both,
    /// Identity-true under the second only.
    Gained,
    /// Identity-true under the first only.
    Lost,
    /// Identity-true under neither.
    Neither,
}

/// One gt identity's boxes as two trackers left them.
#[derive(Debug, Clone, PartialEq)]
pub struct GtChange {
    /// Its id in the gt file.
    pub id: i64,
    /// Each of its boxes: timestep and what changed, in time order.
    pub boxes: Vec<(u32, Change)>,
    /// Timesteps at which the second tracker switches identity on it and the first does not.
    pub new_switches: Vec<u32>,
    /// Timesteps at which the first tracker switches identity on it and the second does not.
    pub gone_switches: Vec<u32>,
}

/// Two trackers' timelines of one sequence, box by box (see [`Timeline::compare`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Timesteps scored.
    pub frames: usize,
    /// Every gt identity, in the timelines' order.
    pub tracks: Vec<GtChange>,
}

impl Timeline {
    /// Compares this timeline (the baseline) with `other`'s, box by box. Both must be of the
    /// same gt boxes (the same sequence and frames: the gt's preprocessing does not depend on the
    /// tracker); `None` if they are not. The gained boxes less the lost ones are the second
    /// tracker's IDTP less the first's, and the new switches less the gone ones its IDSW less the
    /// first's.
    pub fn compare(&self, other: &Timeline) -> Option<Comparison> {
        if self.frames != other.frames || self.tracks.len() != other.tracks.len() {
            return None;
        }
        let mut tracks = Vec::with_capacity(self.tracks.len());
        for (a, b) in self.tracks.iter().zip(&other.tracks) {
            if a.id != b.id || a.boxes.len() != b.boxes.len() {
                return None;
            }
            let mut boxes = Vec::with_capacity(a.boxes.len());
            for (&(ta, sa), &(tb, sb)) in a.boxes.iter().zip(&b.boxes) {
                if ta != tb {
                    return None;
                }
                let change = match (sa == BoxState::True, sb == BoxState::True) {
                    (true, true) => Change::Both,
                    (false, true) => Change::Gained,
                    (true, false) => Change::Lost,
                    (false, false) => Change::Neither,
                };
                boxes.push((ta, change));
            }
            let only = |x: &[u32], y: &[u32]| -> Vec<u32> {
                x.iter().copied().filter(|t| !y.contains(t)).collect()
            };
            tracks.push(GtChange {
                id: a.id,
                boxes,
                new_switches: only(&b.switches, &a.switches),
                gone_switches: only(&a.switches, &b.switches),
            });
        }
        Some(Comparison {
            frames: self.frames,
            tracks,
        })
    }
}

impl Comparison {
    /// How many boxes changed as `change` says.
    pub fn count(&self, change: Change) -> usize {
        self.tracks
            .iter()
            .map(|g| g.boxes.iter().filter(|b| b.1 == change).count())
            .sum()
    }

    /// How many switches the second tracker makes that the first does not, and the reverse.
    pub fn switch_changes(&self) -> (usize, usize) {
        self.tracks.iter().fold((0, 0), |(n, g), t| {
            (n + t.new_switches.len(), g + t.gone_switches.len())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::clear::Clear;
    use crate::metrics::identity::Identity;
    use crate::metrics::preprocess::preprocess;
    use crate::metrics::preprocess::tests::{gt, trk};
    use crate::Benchmark;

    #[test]
    fn a_switch_and_a_miss_are_placed_where_they_happen() {
        // gt 7 walks at x = 0 for frames 1-6; tracker 1 covers it in 1-3, tracker 2 in 4-5, and
        // frame 6 is missed. gt 9 (x = 100) starts in frame 2 and is covered by tracker 3.
        let mut g = Vec::new();
        let mut k = Vec::new();
        for f in 1..=6 {
            g.push(gt(f, 7, 0.0));
            if f >= 2 {
                g.push(gt(f, 9, 100.0));
                k.push(trk(f, 3, 101.0));
            }
            match f {
                1..=3 => k.push(trk(f, 1, 1.0)),
                4 | 5 => k.push(trk(f, 2, 1.0)),
                _ => {}
            }
        }
        g.sort_by_key(|r| r.frame);
        k.sort_by_key(|r| r.frame);
        let d = preprocess(&g, &k, 6, Benchmark::Mot15).unwrap();
        let tl = Timeline::eval(&d);
        assert_eq!(tl.frames, 6);
        let ids: Vec<i64> = tl.tracks.iter().map(|t| t.id).collect();
        assert_eq!(ids, [7, 9], "in order of first box");
        let a = &tl.tracks[0];
        assert_eq!(a.assigned, Some(1), "tracker 1 covers gt 7 longest");
        use BoxState::*;
        let states: Vec<BoxState> = a.boxes.iter().map(|b| b.1).collect();
        assert_eq!(states, [True, True, True, Other, Other, Missed]);
        assert_eq!(
            a.switches,
            [3],
            "the switch to tracker 2 in the fourth frame"
        );
        assert_eq!(tl.tracks[1].boxes.len(), 5);
        assert!(tl.tracks[1].boxes.iter().all(|b| b.1 == True));
        // The counts are the metrics' own.
        let id = Identity::eval(&d);
        assert_eq!(tl.count(True) as i64, id.idtp);
        assert_eq!(tl.switches() as i64, Clear::eval(&d).idsw);
        assert_eq!(
            tl.count(True) + tl.count(Other) + tl.count(Missed),
            d.num_gt_dets
        );
    }

    #[test]
    fn a_comparison_counts_the_difference_in_idtp_and_idsw() {
        // gt 7 at x = 0 in frames 1-6. Tracker A: id 1 in 1-4, id 2 in 5-6 (one switch).
        // Tracker B: id 5 in every frame but 3 (no switch; frame 3 missed).
        let g: Vec<_> = (1..=6).map(|f| gt(f, 7, 0.0)).collect();
        let a: Vec<_> = (1..=6)
            .map(|f| trk(f, if f <= 4 { 1 } else { 2 }, 1.0))
            .collect();
        let b: Vec<_> = (1..=6)
            .filter(|&f| f != 3)
            .map(|f| trk(f, 5, 1.0))
            .collect();
        let da = preprocess(&g, &a, 6, Benchmark::Mot15).unwrap();
        let db = preprocess(&g, &b, 6, Benchmark::Mot15).unwrap();
        let (ta, tb) = (Timeline::eval(&da), Timeline::eval(&db));
        let c = ta.compare(&tb).unwrap();
        use Change::*;
        let changes: Vec<Change> = c.tracks[0].boxes.iter().map(|b| b.1).collect();
        // A keeps id 1 (frames 1-4) for gt 7; B keeps id 5 everywhere it is.
        assert_eq!(changes, [Both, Both, Lost, Both, Gained, Gained]);
        assert_eq!(c.tracks[0].gone_switches, [4]);
        assert!(c.tracks[0].new_switches.is_empty());
        let gained = c.count(Gained) as i64 - c.count(Lost) as i64;
        assert_eq!(gained, Identity::eval(&db).idtp - Identity::eval(&da).idtp);
        let (new, gone) = c.switch_changes();
        assert_eq!(
            new as i64 - gone as i64,
            Clear::eval(&db).idsw - Clear::eval(&da).idsw
        );
        // Another sequence's timeline does not compare.
        let other = preprocess(&g[..5], &a[..5], 5, Benchmark::Mot15).unwrap();
        assert!(ta.compare(&Timeline::eval(&other)).is_none());
    }

    #[test]
    fn no_tracker_boxes_leave_every_box_missed() {
        let g = [gt(1, 4, 0.0), gt(2, 4, 0.0)];
        let d = preprocess(&g, &[], 2, Benchmark::Mot15).unwrap();
        let tl = Timeline::eval(&d);
        assert_eq!(tl.count(BoxState::Missed), 2);
        assert_eq!(tl.tracks[0].assigned, None);
    }
}
