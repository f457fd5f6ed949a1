//! Box IoU exactly as TrackEval computes it (`_calculate_box_ious`, `xywh`), bit for bit.

use crate::records::BBox;

/// Machine epsilon for f64, numpy's `np.finfo('float').eps`.
pub const EPS: f64 = f64::EPSILON;

/// IoU of two `xywh` boxes, with TrackEval's operation order and its guards for empty boxes.
#[inline]
pub fn iou_xywh(a: &BBox, b: &BBox) -> f64 {
    let (ax1, ay1) = (a.x + a.w, a.y + a.h);
    let (bx1, by1) = (b.x + b.w, b.y + b.h);
    let iw = (ax1.min(bx1) - a.x.max(b.x)).max(0.0);
    let ih = (ay1.min(by1) - a.y.max(b.y)).max(0.0);
    let mut inter = iw * ih;
    let area1 = (ax1 - a.x) * (ay1 - a.y);
    let area2 = (bx1 - b.x) * (by1 - b.y);
    let mut union = area1 + area2 - inter;
    if area1 <= EPS || area2 <= EPS || union <= EPS {
        inter = 0.0;
    }
    if union <= EPS {
        union = 1.0;
    }
    inter / union
}

/// Fills `out` (row-major, `gt.len() x trk.len()`) with the IoU of every pair.
pub fn iou_matrix(gt: &[BBox], trk: &[BBox], out: &mut Vec<f64>) {
    out.clear();
    out.reserve(gt.len() * trk.len());
    for g in gt {
        for t in trk {
            out.push(iou_xywh(g, t));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        let a = BBox::new(0., 0., 10., 10.);
        assert_eq!(iou_xywh(&a, &a), 1.0);
        assert_eq!(iou_xywh(&a, &BBox::new(5., 0., 10., 10.)), 50.0 / 150.0);
        assert_eq!(iou_xywh(&a, &BBox::new(20., 20., 1., 1.)), 0.0);
        assert_eq!(iou_xywh(&a, &BBox::new(0., 0., 0., 10.)), 0.0);
    }
}
