//! Trajectories out (reference section 10): clusters become identities; member boxes are joined,
//! gaps interpolated linearly, optionally smoothed, extended a few frames at both ends, completed
//! where the image border cuts them, and written as MOTChallenge records.

use tnt_mot::{BBox, TrackRecord};

use crate::config::TrackerConfig;
use crate::egomotion::median;
use crate::reunite::{centre_speed, SPEED_FRAMES};
use crate::tracklet::Tracklet;

/// Builds output records from clusters of a run over frames `1..=len`. Frames are in the run's
/// numbering, shifted by `frame_offset`.
pub fn trajectories(
    tr: &[Tracklet],
    clusters: &[Vec<usize>],
    cfg: &TrackerConfig,
    frame_offset: u32,
    len: u32,
) -> Vec<TrackRecord> {
    let mut out = Vec::new();
    let mut id = 0i64;
    for members in clusters {
        let start = members.iter().map(|&m| tr[m].start).min().unwrap_or(1);
        let end = members.iter().map(|&m| tr[m].end()).max().unwrap_or(0);
        let n = (end - start + 1) as usize;
        let mut boxes: Vec<Option<(BBox, f64)>> = vec![None; n];
        // Later members (by end frame) win where tracklets overlap.
        for &m in members {
            let t = &tr[m];
            for (k, b) in t.boxes.iter().enumerate() {
                boxes[(t.start - start) as usize + k] = Some((*b, t.scores[k]));
            }
        }
        let observed = boxes.iter().filter(|b| b.is_some()).count();
        if observed < cfg.min_track_len {
            continue;
        }
        if cfg.interpolate {
            interpolate(&mut boxes, cfg.max_interp_gap as usize);
        }
        if cfg.smooth > 0 {
            smooth(&mut boxes, cfg.smooth);
        }
        id += 1;
        let before = extrapolate(
            &boxes,
            cfg.gate_fit_frames,
            start.saturating_sub(1).min(cfg.extend) as usize,
            false,
        );
        let after = extrapolate(
            &boxes,
            cfg.gate_fit_frames,
            len.saturating_sub(end).min(cfg.extend) as usize,
            true,
        );
        let frames = (start - before.len() as u32..)
            .zip(before.iter().rev())
            .chain(
                (start..)
                    .zip(boxes.iter())
                    .filter_map(|(f, b)| Some((f, b.as_ref()?))),
            )
            .chain((end + 1..).zip(after.iter()));
        for (f, &(bbox, score)) in frames {
            out.push(TrackRecord {
                frame: f + frame_offset,
                id,
                bbox,
                score,
            });
        }
    }
    out
}

/// A box side within this many pixels of the image's edge counts as cut by it.
const BORDER_MARGIN: f64 = 2.0;

/// Gives each box that the `w x h` image's border cuts (a side within 2 px of an edge, the
/// opposite side clear) the median width or height of its trajectory's uncut boxes within
/// `window` frames, keeping the inner side: the box then reaches past the border, as a MOT ground
/// truth box of a person partly outside the image does. `records` come trajectory by trajectory,
/// in frame order (as `trajectories` makes them), in image coordinates.
pub fn complete_at_border(records: &mut [TrackRecord], (w, h): (f64, f64), window: u32) {
    let cut = |b: &BBox| {
        let (l, r) = (b.x <= BORDER_MARGIN, b.x2() >= w - BORDER_MARGIN);
        let (t, bo) = (b.y <= BORDER_MARGIN, b.y2() >= h - BORDER_MARGIN);
        [l && !r, r && !l, t && !bo, bo && !t]
    };
    let (mut ws, mut hs, mut cuts) = (Vec::new(), Vec::new(), Vec::new());
    for run in records.chunk_by_mut(|a, b| a.id == b.id) {
        cuts.clear();
        cuts.extend(run.iter().map(|r| cut(&r.bbox)));
        let mut lo = 0;
        for k in 0..run.len() {
            let [l, r, t, b] = cuts[k];
            let f = run[k].frame;
            while run[lo].frame + window < f {
                lo += 1;
            }
            if !(l || r || t || b) {
                continue;
            }
            ws.clear();
            hs.clear();
            for (q, c) in run[lo..].iter().zip(&cuts[lo..]) {
                if q.frame > f + window {
                    break;
                }
                if !c.contains(&true) {
                    ws.push(q.bbox.w);
                    hs.push(q.bbox.h);
                }
            }
            if ws.is_empty() {
                continue;
            }
            let (mw, mh) = (median(&mut ws), median(&mut hs));
            let bb = &mut run[k].bbox;
            if (l || r) && mw > bb.w {
                if l {
                    bb.x = bb.x2() - mw;
                }
                bb.w = mw;
            }
            if (t || b) && mh > bb.h {
                if t {
                    bb.y = bb.y2() - mh;
                }
                bb.h = mh;
            }
        }
    }
}

/// Holds each trajectory's first and last box still for up to `cfg.hold` frames beyond it, within
/// frames `lo..=hi`, where the person stands: the end's last 10 boxes (`SPEED_FRAMES`) moved less
/// than `cfg.hold_speed` box heights per frame, and the end box keeps `cfg.reunite_border` box
/// widths from the left and right sides of an image `width` wide. `records` come trajectory by
/// trajectory, in frame order (as `trajectories` makes them), and so does the result.
pub fn hold_still(
    records: Vec<TrackRecord>,
    width: f64,
    (lo, hi): (u32, u32),
    cfg: &TrackerConfig,
) -> Vec<TrackRecord> {
    if cfg.hold == 0 {
        return records;
    }
    let standing = |end: &TrackRecord, inner: &TrackRecord| {
        let e = &end.bbox;
        let frames = end.frame.abs_diff(inner.frame).max(1) as f64;
        let margin = cfg.reunite_border * e.w;
        centre_speed(&inner.bbox, e, frames, e.h) < cfg.hold_speed
            && e.x >= margin
            && e.x2() <= width - margin
    };
    let mut out = Vec::with_capacity(records.len());
    for run in records.chunk_by(|a, b| a.id == b.id) {
        let n = run.len();
        let (first, last) = (&run[0], &run[n - 1]);
        if n >= SPEED_FRAMES && standing(first, &run[SPEED_FRAMES - 1]) {
            let from = first.frame.saturating_sub(cfg.hold).max(lo);
            out.extend((from..first.frame).map(|frame| TrackRecord { frame, ..*first }));
        }
        out.extend_from_slice(run);
        if n >= SPEED_FRAMES && standing(last, &run[n - SPEED_FRAMES]) {
            let to = last.frame.saturating_add(cfg.hold).min(hi);
            out.extend((last.frame + 1..=to).map(|frame| TrackRecord { frame, ..*last }));
        }
    }
    out
}

/// Boxes for the `steps` frames after the last present entry of `boxes` (`forward`) or before the
/// first one (nearest first), moving at the constant velocity between the end box and the box up
/// to `fit` frames inside; size and score are held. None when fewer than two boxes are present
/// within those frames.
pub fn extrapolate(
    boxes: &[Option<(BBox, f64)>],
    fit: usize,
    steps: usize,
    forward: bool,
) -> Vec<(BBox, f64)> {
    let present = |k: &usize| boxes[*k].is_some();
    let (Some(first), Some(last)) = (
        boxes.iter().position(Option::is_some),
        boxes.iter().rposition(Option::is_some),
    ) else {
        return Vec::new();
    };
    let (edge, inner) = if forward {
        let lo = last.saturating_sub(fit.max(2) - 1);
        (last, (lo..=last).find(present))
    } else {
        let hi = (first + fit.max(2) - 1).min(last);
        (first, (first..=hi).rev().find(present))
    };
    let Some(inner) = inner.filter(|&k| k != edge) else {
        return Vec::new();
    };
    let (e, score) = boxes[edge].expect("present");
    let i = boxes[inner].expect("present").0;
    let span = edge as f64 - inner as f64;
    let (vx, vy) = ((e.x - i.x) / span, (e.y - i.y) / span);
    (1..=steps)
        .map(|s| {
            let d = if forward { s as f64 } else { -(s as f64) };
            (BBox::new(e.x + vx * d, e.y + vy * d, e.w, e.h), score)
        })
        .collect()
}

/// Fills runs of missing frames no longer than `max_gap` by linear interpolation of corners and score.
pub fn interpolate(boxes: &mut [Option<(BBox, f64)>], max_gap: usize) {
    let mut last: Option<usize> = None;
    for k in 0..boxes.len() {
        if boxes[k].is_none() {
            continue;
        }
        if let Some(p) = last {
            let gap = k - p - 1;
            if gap > 0 && gap <= max_gap {
                let (a, sa) = boxes[p].expect("observed");
                let (b, sb) = boxes[k].expect("observed");
                for (q, slot) in boxes.iter_mut().enumerate().take(k).skip(p + 1) {
                    let f = (q - p) as f64 / (k - p) as f64;
                    let lerp = |u: f64, v: f64| u + (v - u) * f;
                    let x0 = lerp(a.x, b.x);
                    let y0 = lerp(a.y, b.y);
                    let x1 = lerp(a.x2(), b.x2());
                    let y1 = lerp(a.y2(), b.y2());
                    *slot = Some((BBox::new(x0, y0, x1 - x0, y1 - y0), lerp(sa, sb)));
                }
            }
        }
        last = Some(k);
    }
}

/// Centred moving average of corners over ±`half` frames, within each run of present frames.
pub fn smooth(boxes: &mut [Option<(BBox, f64)>], half: usize) {
    let orig: Vec<Option<(BBox, f64)>> = boxes.to_vec();
    for k in 0..boxes.len() {
        if orig[k].is_none() {
            continue;
        }
        let (mut x0, mut y0, mut x1, mut y1, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let lo = k.saturating_sub(half);
        let hi = (k + half).min(boxes.len() - 1);
        for (b, _) in orig[lo..=hi].iter().flatten() {
            x0 += b.x;
            y0 += b.y;
            x1 += b.x2();
            y1 += b.y2();
            n += 1.0;
        }
        let s = orig[k].expect("present").1;
        boxes[k] = Some((BBox::new(x0 / n, y0 / n, (x1 - x0) / n, (y1 - y0) / n), s));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        #[test]
        fn border_completion_only_grows_cut_boxes_inward_sides_kept(
            boxes in proptest::collection::vec(
                (0u32..3, 0u32..4, -5.0f64..120.0, -5.0f64..90.0, 1.0f64..60.0, 1.0f64..60.0),
                0..40,
            ),
            window in 0u32..10,
        ) {
            // Trajectory by trajectory, frames ascending with gaps, as the stage expects.
            let mut recs: Vec<TrackRecord> = boxes
                .iter()
                .map(|&(id, step, x, y, w, h)| TrackRecord {
                    frame: step,
                    id: id as i64,
                    bbox: BBox::new(x, y, w, h),
                    score: 1.0,
                })
                .collect();
            recs.sort_by_key(|r| (r.id, r.frame));
            let mut frame = 0;
            for r in recs.iter_mut() {
                frame += r.frame + 1;
                r.frame = frame;
            }
            let before = recs.clone();
            complete_at_border(&mut recs, (100.0, 80.0), window);
            for (a, b) in before.iter().zip(&recs) {
                let (p, q) = (a.bbox, b.bbox);
                proptest::prop_assert!(q.w >= p.w && q.h >= p.h);
                // A grown box keeps one of its sides in each direction where it grew.
                let same = |u: f64, v: f64| (u - v).abs() < 1e-9;
                proptest::prop_assert!(q.w == p.w || q.x == p.x || same(q.x2(), p.x2()));
                proptest::prop_assert!(q.h == p.h || q.y == p.y || same(q.y2(), p.y2()));
                proptest::prop_assert!((a.frame, a.id) == (b.frame, b.id));
                let inside = p.x > 2.0 && p.x2() < 98.0 && p.y > 2.0 && p.y2() < 78.0;
                proptest::prop_assert!(!inside || q == p, "an uncut box changed");
            }
        }
    }

    #[test]
    fn boxes_cut_by_the_border_get_their_full_size() {
        let rec = |frame: u32, id: i64, x: f64, y: f64, w: f64, h: f64| TrackRecord {
            frame,
            id,
            bbox: BBox::new(x, y, w, h),
            score: 1.0,
        };
        let (w, h) = (100.0, 80.0);
        let mut r = vec![
            // Trajectory 1 leaves through the right side: 20 wide until cut to 12, then 6.
            rec(1, 1, 60.0, 10.0, 20.0, 40.0),
            rec(2, 1, 70.0, 10.0, 20.0, 40.0),
            rec(3, 1, 76.0, 10.0, 20.0, 40.0),
            rec(4, 1, 88.0, 10.0, 12.0, 40.0),
            rec(5, 1, 94.0, 10.0, 6.0, 40.0),
            // Trajectory 2 enters from the left, cut at frame 1, and is cut by the bottom at 3.
            rec(1, 2, 0.0, 10.0, 5.0, 30.0),
            rec(2, 2, 3.0, 10.0, 10.0, 30.0),
            rec(3, 2, 10.0, 60.0, 10.0, 20.0),
            // Trajectory 3 is cut in every frame: nothing to take a size from.
            rec(1, 3, 0.0, 0.0, 4.0, 4.0),
            rec(2, 3, 0.0, 0.0, 5.0, 5.0),
        ];
        let before = r.clone();
        complete_at_border(&mut r, (w, h), 60);
        assert_eq!(r[..3], before[..3], "uncut boxes stay");
        assert_eq!(
            r[3].bbox,
            BBox::new(88.0, 10.0, 20.0, 40.0),
            "the left side is kept"
        );
        assert_eq!(r[4].bbox, BBox::new(94.0, 10.0, 20.0, 40.0));
        assert_eq!(
            r[5].bbox,
            BBox::new(-5.0, 10.0, 10.0, 30.0),
            "the right side is kept"
        );
        assert_eq!(
            r[7].bbox,
            BBox::new(10.0, 60.0, 10.0, 30.0),
            "the top is kept"
        );
        assert_eq!(r[8..], before[8..]);
        // A window of 1 frame sees only frame 3's uncut neighbour for frame 4, none for frame 5.
        let mut r2 = before.clone();
        complete_at_border(&mut r2, (w, h), 1);
        assert_eq!(r2[3].bbox.w, 20.0);
        assert_eq!(r2[4], before[4], "no uncut box within the window");
    }

    #[test]
    fn standing_ends_are_held_still_within_the_run_and_clear_of_the_sides() {
        // Trajectory 1 stands at x = 50 over frames 20..=39, trajectory 2 walks 2 px per frame
        // over the same frames, and trajectory 3 stands 5 px (a quarter of its width) from the left side.
        let run = |id: i64, x0: f64, vx: f64| {
            (20..40).map(move |f| TrackRecord {
                frame: f,
                id,
                bbox: BBox::new(x0 + vx * (f - 20) as f64, 10.0, 20.0, 50.0),
                score: 0.5,
            })
        };
        let recs: Vec<TrackRecord> = run(1, 50.0, 0.0)
            .chain(run(2, 100.0, 2.0))
            .chain(run(3, 5.0, 0.0))
            .collect();
        let cfg = TrackerConfig {
            hold: 15,
            ..TrackerConfig::default()
        };
        let out = hold_still(recs.clone(), 400.0, (12, 45), &cfg);
        let frames =
            |id| -> Vec<u32> { out.iter().filter(|r| r.id == id).map(|r| r.frame).collect() };
        // Held from frame 12 (the run's first; 15 would reach 5) to 45 (the run's last; 54).
        assert_eq!(frames(1), (12..=45).collect::<Vec<_>>());
        assert!(out
            .iter()
            .filter(|r| r.id == 1 && !(20..40).contains(&r.frame))
            .all(|r| r.bbox == recs[0].bbox && r.score == 0.5));
        assert_eq!(frames(2), (20..40).collect::<Vec<_>>(), "walking: not held");
        assert_eq!(
            frames(3),
            (20..40).collect::<Vec<_>>(),
            "at the side: not held"
        );
        // Trajectory by trajectory, in frame order, as before.
        assert!(out
            .windows(2)
            .all(|w| w[0].id != w[1].id || w[0].frame < w[1].frame));
        let off = TrackerConfig { hold: 0, ..cfg };
        assert_eq!(hold_still(recs.clone(), 400.0, (1, 100), &off), recs);
    }

    #[test]
    fn interpolation_fills_gaps() {
        let mut b = vec![
            Some((BBox::new(0., 0., 10., 10.), 1.0)),
            None,
            None,
            Some((BBox::new(30., 0., 10., 10.), 0.4)),
        ];
        interpolate(&mut b, 5);
        assert_eq!(b[1].unwrap().0, BBox::new(10., 0., 10., 10.));
        assert!((b[2].unwrap().1 - 0.6).abs() < 1e-12);
        let mut c = vec![
            Some((BBox::new(0., 0., 10., 10.), 1.0)),
            None,
            None,
            Some((BBox::new(30., 0., 10., 10.), 1.0)),
        ];
        interpolate(&mut c, 1);
        assert!(c[1].is_none(), "gaps longer than the limit stay open");
    }

    #[test]
    fn two_tracklets_become_one_identity() {
        let t = |s: u32, n: usize, x: f64| crate::tracklet::moving(s, n, x, 1.0, (0.0, 10.0, 10.0));
        let tr = vec![t(1, 3, 0.0), t(6, 2, 5.0), t(1, 2, 100.0)];
        let cfg = TrackerConfig::default();
        let cfg = TrackerConfig { extend: 0, ..cfg };
        let recs = trajectories(&tr, &[vec![0, 1], vec![2]], &cfg, 10, 20);
        let ids: Vec<(u32, i64)> = recs.iter().map(|r| (r.frame, r.id)).collect();
        assert_eq!(
            ids,
            vec![
                (11, 1),
                (12, 1),
                (13, 1),
                (14, 1),
                (15, 1),
                (16, 1),
                (17, 1),
                (11, 2),
                (12, 2)
            ]
        );
    }

    #[test]
    fn ends_are_extended_at_constant_velocity_within_the_run() {
        // One object moving +2 px per frame over frames 2..=6 of a 7-frame run.
        let t = crate::tracklet::moving(2, 5, 10.0, 2.0, (5.0, 10.0, 20.0));
        let cfg = TrackerConfig {
            extend: 2,
            smooth: 0,
            ..TrackerConfig::default()
        };
        let recs = trajectories(&[t], &[vec![0]], &cfg, 0, 7);
        let got: Vec<(u32, f64)> = recs.iter().map(|r| (r.frame, r.bbox.x)).collect();
        // One frame is left before (frame 1) and one after (frame 7): the run's bounds clip both.
        assert_eq!(
            got,
            vec![
                (1, 8.0),
                (2, 10.0),
                (3, 12.0),
                (4, 14.0),
                (5, 16.0),
                (6, 18.0),
                (7, 20.0)
            ]
        );
        assert!(recs.iter().all(|r| r.bbox.w == 10.0 && r.bbox.h == 20.0));
        // Extension of a lone box: nothing to take a velocity from.
        let one = vec![Some((BBox::new(0.0, 0.0, 1.0, 1.0), 1.0))];
        assert!(extrapolate(&one, 10, 3, true).is_empty());
        let mut gap = vec![None; 6];
        gap[1] = Some((BBox::new(0.0, 0.0, 1.0, 1.0), 1.0));
        gap[4] = Some((BBox::new(3.0, 6.0, 1.0, 1.0), 0.5));
        let fwd = extrapolate(&gap, 10, 2, true);
        assert_eq!(fwd[0].0, BBox::new(4.0, 8.0, 1.0, 1.0));
        assert_eq!(fwd[1], (BBox::new(5.0, 10.0, 1.0, 1.0), 0.5));
        let back = extrapolate(&gap, 10, 1, false);
        assert_eq!(back[0], (BBox::new(-1.0, -2.0, 1.0, 1.0), 1.0));
    }
}
