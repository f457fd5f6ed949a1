//! ORB feature points (kornia-imgproc: multi-scale FAST, Harris ranking, rotated BRIEF) on grey
//! frames, with points on detection boxes removed (people move; the estimate must see the scene),
//! and brute-force Hamming matching with Lowe's ratio test and a cross-check.

use tnt_mot::BBox;

use crate::frame::Gray;
use crate::{GeomError, Pt};

/// Settings of feature extraction and matching.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureOptions {
    /// Frames wider than this are box-downscaled by an integer factor first.
    pub max_width: usize,
    /// Keypoints kept per frame.
    pub keypoints: usize,
    /// ORB pyramid levels (scale factor 1.2 each); consecutive frames barely change scale.
    pub scales: usize,
    /// Lowe's ratio: best / second-best Hamming distance must be below this.
    pub ratio: f32,
    /// Largest Hamming distance (of 256 bits) accepted.
    pub max_distance: u32,
    /// Detection boxes are grown by this fraction before their points are dropped.
    pub box_margin: f64,
}

impl Default for FeatureOptions {
    fn default() -> Self {
        FeatureOptions {
            max_width: 960,
            keypoints: 700,
            scales: 4,
            ratio: 0.8,
            max_distance: 64,
            box_margin: 0.1,
        }
    }
}

/// The points of one frame (full-resolution coordinates) and their 256-bit descriptors.
#[derive(Debug, Clone, Default)]
pub struct Features {
    /// Point positions.
    pub points: Vec<Pt>,
    /// ORB descriptors, one per point.
    pub descriptors: Vec<[u8; 32]>,
}

/// Whether `p` lies inside any box grown by `margin` of its size.
pub(crate) fn on_boxes(p: Pt, boxes: &[BBox], margin: f64) -> bool {
    boxes.iter().any(|b| {
        let (mx, my) = (b.w * margin, b.h * margin);
        p[0] >= b.x - mx && p[0] <= b.x + b.w + mx && p[1] >= b.y - my && p[1] <= b.y + b.h + my
    })
}

/// ORB features of a frame, without points on `boxes` (full-resolution coordinates).
pub fn extract(gray: &Gray, boxes: &[BBox], opts: &FeatureOptions) -> Result<Features, GeomError> {
    let size = kornia_image::ImageSize {
        width: gray.width,
        height: gray.height,
    };
    let img = kornia_image::Image::<u8, 1>::from_size_slice(size, &gray.data)
        .map_err(|e| GeomError::Features(e.to_string()))?;
    let orb = kornia_imgproc::features::OrbDetector {
        n_keypoints: opts.keypoints,
        n_scales: opts.scales.max(1),
        ..Default::default()
    };
    let f = orb
        .detect_and_extract_u8(&img)
        .map_err(|e| GeomError::Features(e.to_string()))?;
    let s = gray.scale as f64;
    let mut out = Features::default();
    for (xy, d) in f.keypoints_xy.iter().zip(&f.descriptors) {
        let p = [xy[0] as f64 * s, xy[1] as f64 * s];
        if !on_boxes(p, boxes, opts.box_margin) {
            out.points.push(p);
            out.descriptors.push(*d);
        }
    }
    Ok(out)
}

/// Mutual nearest neighbours in Hamming distance that pass the ratio test: `(index in a, index in b)`.
pub fn match_features(a: &Features, b: &Features, opts: &FeatureOptions) -> Vec<(usize, usize)> {
    kornia_imgproc::features::match_descriptors(
        &a.descriptors,
        &b.descriptors,
        Some(opts.max_distance),
        true,
        Some(opts.ratio),
    )
}

/// The matched point pairs of two frames.
pub fn matched_points(a: &Features, b: &Features, opts: &FeatureOptions) -> (Vec<Pt>, Vec<Pt>) {
    let m = match_features(a, b, opts);
    (
        m.iter().map(|&(i, _)| a.points[i]).collect(),
        m.iter().map(|&(_, j)| b.points[j]).collect(),
    )
}
