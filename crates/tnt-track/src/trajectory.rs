//! Trajectories out (reference section 10): clusters become identities; member boxes are joined,
//! gaps interpolated linearly, optionally smoothed, and written as MOTChallenge records.

use tnt_mot::{BBox, TrackRecord};

use crate::config::TrackerConfig;
use crate::tracklet::Tracklet;

/// Builds output records from clusters. Frames are in the tracking run's numbering, shifted by `frame_offset`.
pub fn trajectories(
    tr: &[Tracklet],
    clusters: &[Vec<usize>],
    cfg: &TrackerConfig,
    frame_offset: u32,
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
        for (k, b) in boxes.iter().enumerate() {
            if let Some((bbox, score)) = b {
                out.push(TrackRecord {
                    frame: start + k as u32 + frame_offset,
                    id,
                    bbox: *bbox,
                    score: *score,
                });
            }
        }
    }
    out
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
                for q in p + 1..k {
                    let f = (q - p) as f64 / (k - p) as f64;
                    let lerp = |u: f64, v: f64| u + (v - u) * f;
                    let x0 = lerp(a.x, b.x);
                    let y0 = lerp(a.y, b.y);
                    let x1 = lerp(a.x2(), b.x2());
                    let y1 = lerp(a.y2(), b.y2());
                    boxes[q] = Some((BBox::new(x0, y0, x1 - x0, y1 - y0), lerp(sa, sb)));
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
        let t = |s: u32, n: usize, x: f64| Tracklet {
            start: s,
            boxes: (0..n)
                .map(|i| BBox::new(x + i as f64, 0., 10., 10.))
                .collect(),
            scores: vec![1.0; n],
            sources: vec![0; n],
        };
        let tr = vec![t(1, 3, 0.0), t(6, 2, 5.0), t(1, 2, 100.0)];
        let cfg = TrackerConfig::default();
        let recs = trajectories(&tr, &[vec![0, 1], vec![2]], &cfg, 10);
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
}
