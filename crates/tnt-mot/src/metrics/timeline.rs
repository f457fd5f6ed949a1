//! The identity timeline of one sequence, what `tnt eval --timeline` draws: for every gt identity,
//! which of its boxes are identity-true (covered at IoU >= 0.5 by the tracker identity that the
//! IDF1 matching gives it, so they are its IDTP), which are covered only under another tracker
//! identity (CLEAR's match of that frame), and which are missed; and where CLEAR counts an
//! identity switch.

use super::clear::Clear;
use super::identity::{Matching, THRESHOLD};
use super::preprocess::SeqData;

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
    /// [`super::identity::Identity::eval`] and [`Clear::eval`] compute them: the `True` boxes
    /// number exactly the IDTP, and the switches the IDSW.
    pub fn eval(d: &SeqData) -> Timeline {
        let ng = d.num_gt_ids;
        // The IDF1 matching: which tracker identity each gt identity gets.
        let mut assigned: Vec<Option<u32>> = vec![None; ng];
        if d.num_gt_dets > 0 && d.num_tracker_dets > 0 {
            let m = Matching::of(d);
            for &k in &m.chosen {
                if m.potential[k] > 0.0 {
                    assigned[m.ends[k].0] = Some(m.ends[k].1 as u32);
                }
            }
        }
        let mut buf = Vec::new();
        // CLEAR's matches, frame by frame.
        let mut clear: Vec<(u32, u32, u32)> = Vec::new();
        Clear::eval_with(d, |t, gi, tj| clear.push((t as u32, gi, tj)));
        let mut tracks: Vec<GtTimeline> = (0..ng)
            .map(|g| GtTimeline {
                id: d.gt_label(g),
                assigned: assigned[g].map(|t| d.tracker_label(t as usize)),
                boxes: Vec::new(),
                switches: Vec::new(),
            })
            .collect();
        let mut last = vec![None::<u32>; ng];
        let mut c = 0;
        for t in 0..d.num_timesteps {
            let ts = d.timestep(t, &mut buf);
            let m = ts.trk_ids.len();
            let c0 = c;
            while c < clear.len() && clear[c].0 as usize == t {
                let (_, gi, tj) = clear[c];
                let g = gi as usize;
                if last[g].is_some_and(|l| l != tj) {
                    tracks[g].switches.push(t as u32);
                }
                last[g] = Some(tj);
                c += 1;
            }
            let matched = &clear[c0..c];
            for (i, &gi) in ts.gt_ids.iter().enumerate() {
                let g = gi as usize;
                let own = assigned[g].is_some_and(|a| {
                    ts.trk_ids
                        .iter()
                        .enumerate()
                        .any(|(j, &tj)| tj == a && ts.sim[i * m + j] >= THRESHOLD)
                });
                let state = if own {
                    BoxState::True
                } else if matched.iter().any(|&(_, mg, _)| mg == gi) {
                    BoxState::Other
                } else {
                    BoxState::Missed
                };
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

#[cfg(test)]
mod tests {
    use super::*;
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
    fn no_tracker_boxes_leave_every_box_missed() {
        let g = [gt(1, 4, 0.0), gt(2, 4, 0.0)];
        let d = preprocess(&g, &[], 2, Benchmark::Mot15).unwrap();
        let tl = Timeline::eval(&d);
        assert_eq!(tl.count(BoxState::Missed), 2);
        assert_eq!(tl.tracks[0].assigned, None);
    }
}
