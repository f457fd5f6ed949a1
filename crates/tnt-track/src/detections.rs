//! Per-frame detection filtering (reference section 6.1): score threshold, containment suppression, clipping.

use tnt_mot::{BBox, Detection};

/// A detection kept for tracking, with its index in the original detection list.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Det {
    /// 1-based frame.
    pub frame: u32,
    /// Clipped box.
    pub bbox: BBox,
    /// Detector score.
    pub score: f64,
    /// Index into the detection file's records (for appearance lookups).
    pub source: usize,
}

/// Clips a box to a `w x h` image; `None` when nothing of it remains.
pub fn clip(b: &BBox, w: f64, h: f64) -> Option<BBox> {
    let x0 = b.x.max(0.0);
    let y0 = b.y.max(0.0);
    let x1 = (b.x + b.w).min(w);
    let y1 = (b.y + b.h).min(h);
    (x1 - x0 >= 1.0 && y1 - y0 >= 1.0).then(|| BBox::new(x0, y0, x1 - x0, y1 - y0))
}

fn intersection(a: &BBox, b: &BBox) -> f64 {
    let iw = (a.x2().min(b.x2()) - a.x.max(b.x)).max(0.0);
    let ih = (a.y2().min(b.y2()) - a.y.max(b.y)).max(0.0);
    iw * ih
}

/// Filters one frame's detections: score > `thresh`, then containment suppression (if the intersection
/// covers more than `merge` of either box, the lower-scored one goes), then clipping to the image.
pub fn filter_frame(
    dets: &[Det],
    thresh: f64,
    merge: f64,
    image: Option<(f64, f64)>,
    out: &mut Vec<Det>,
) {
    let start = out.len();
    let mut order: Vec<usize> = (0..dets.len())
        .filter(|&i| dets[i].score > thresh)
        .collect();
    order.sort_by(|&a, &b| dets[b].score.total_cmp(&dets[a].score).then(a.cmp(&b)));
    for i in order {
        let d = &dets[i];
        let inside = out[start..].iter().any(|k| {
            let inter = intersection(&d.bbox, &k.bbox);
            inter > merge * d.bbox.area() || inter > merge * k.bbox.area()
        });
        if merge < 1.0 && inside {
            continue;
        }
        let bbox = match image {
            Some((w, h)) => match clip(&d.bbox, w, h) {
                Some(b) => b,
                None => continue,
            },
            None => d.bbox,
        };
        out.push(Det { bbox, ..*d });
    }
    // Keep file order within the frame for determinism independent of score ties.
    out[start..].sort_by_key(|d| d.source);
}

/// Brings a detection file's scores to 0..1 as `norm` asks; returns whether they changed. Rank
/// normalisation maps each score to the fraction of the file's scores at or below it, so ties stay
/// ties and the order is kept; quantiles at or below `floor` become 0.
pub fn normalise_scores(
    dets: &mut [Detection],
    norm: crate::config::ScoreNorm,
    floor: f64,
) -> bool {
    use crate::config::ScoreNorm;
    let rank = match norm {
        ScoreNorm::None => false,
        ScoreNorm::Rank => true,
        ScoreNorm::Auto => dets.iter().any(|d| d.score > 1.0),
    };
    if !rank || dets.is_empty() {
        return false;
    }
    let mut sorted: Vec<f64> = dets.iter().map(|d| d.score).collect();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len() as f64;
    for d in dets.iter_mut() {
        let at_or_below = sorted.partition_point(|&s| s <= d.score);
        let q = at_or_below as f64 / n;
        d.score = if q <= floor { 0.0 } else { q };
    }
    true
}

/// Groups detections by frame (1..=len) and filters every frame; returns per-frame offsets into the list.
pub fn prepare(
    dets: &[Detection],
    len: u32,
    thresh: f64,
    merge: f64,
    image: Option<(f64, f64)>,
) -> (Vec<Det>, Vec<usize>) {
    let mut by_frame: Vec<Vec<Det>> = vec![Vec::new(); len as usize + 1];
    for (i, d) in dets.iter().enumerate() {
        if d.frame >= 1 && d.frame <= len {
            by_frame[d.frame as usize].push(Det {
                frame: d.frame,
                bbox: d.bbox,
                score: d.score,
                source: i,
            });
        }
    }
    let mut out = Vec::with_capacity(dets.len());
    let mut off = vec![0usize; len as usize + 2];
    for f in 1..=len as usize {
        off[f] = out.len();
        filter_frame(&by_frame[f], thresh, merge, image, &mut out);
    }
    off[len as usize + 1] = out.len();
    off[0] = 0;
    (out, off)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rank_normalisation_only_for_scores_beyond_one() {
        use crate::config::ScoreNorm;
        let mk = |s: &[f64]| -> Vec<Detection> {
            s.iter()
                .map(|&score| Detection {
                    frame: 1,
                    bbox: BBox::new(0.0, 0.0, 1.0, 1.0),
                    score,
                })
                .collect()
        };
        let mut a = mk(&[0.9, 0.2, 0.5]);
        assert!(!normalise_scores(&mut a, ScoreNorm::Auto, 0.0));
        assert_eq!(a[0].score, 0.9);
        let mut b = mk(&[80.0, 3.0, 40.0, 40.0]);
        assert!(normalise_scores(&mut b, ScoreNorm::Auto, 0.0));
        let s: Vec<f64> = b.iter().map(|d| d.score).collect();
        assert_eq!(s, vec![1.0, 0.25, 0.75, 0.75]);
        let mut c = mk(&[0.9, 0.2]);
        assert!(normalise_scores(&mut c, ScoreNorm::Rank, 0.0));
        assert_eq!(c[1].score, 0.5);
        let mut d = mk(&[80.0]);
        assert!(!normalise_scores(&mut d, ScoreNorm::None, 0.0));
        let mut e = mk(&[80.0, 3.0, 40.0, 40.0]);
        normalise_scores(&mut e, ScoreNorm::Auto, 0.3);
        assert_eq!(e[1].score, 0.0);
        assert_eq!(e[2].score, 0.75);
    }

    fn d(x: f64, s: f64, i: usize) -> Det {
        Det {
            frame: 1,
            bbox: BBox::new(x, 0.0, 10.0, 20.0),
            score: s,
            source: i,
        }
    }

    #[test]
    fn threshold_containment_and_clip() {
        let dets = [
            d(0.0, 0.9, 0),
            d(1.0, 0.5, 1),
            d(50.0, -0.1, 2),
            d(95.0, 0.8, 3),
        ];
        let mut out = Vec::new();
        filter_frame(&dets, 0.0, 0.7, Some((100.0, 100.0)), &mut out);
        assert_eq!(out.len(), 2, "{out:?}");
        assert_eq!(out[0].source, 0);
        assert_eq!(out[1].bbox, BBox::new(95.0, 0.0, 5.0, 20.0));
    }
}
