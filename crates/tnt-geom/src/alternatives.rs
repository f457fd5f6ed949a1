//! The point matchers that ORB ([`crate::features`]) was measured against, for `tnt bench features`.
//! SIFT (kornia-imgproc: DoG extrema, 128-d descriptors, L2 ratio test and cross-check) and
//! pyramidal Lucas-Kanade flow (kornia-imgproc) of the ORB corners with a forward-backward check.
//! All three drop points on detection boxes and report full-resolution coordinates.

use kornia_image::{Image, ImageSize};
use kornia_imgproc::features::{
    sift_detect_and_compute, sift_match_descriptors, FirstOctave, SiftConfig, SiftWorkspace,
    DESCR_LEN,
};
use kornia_imgproc::optical_flow_pyr_lk::{calc_optical_flow_pyr_lk, PyrLKParams};
use tnt_mot::BBox;

use crate::features::{extract, matched_points, on_boxes, FeatureOptions};
use crate::frame::Gray;
use crate::{GeomError, Pt};

/// A way of finding corresponding points in two frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointMatcher {
    /// ORB points and Hamming matching (what `tnt` uses).
    Orb,
    /// SIFT points and L2 matching.
    Sift,
    /// ORB corners of the first frame tracked into the second by pyramidal LK flow.
    Flow,
}

impl PointMatcher {
    /// Every matcher, ORB first.
    pub const ALL: [PointMatcher; 3] = [PointMatcher::Orb, PointMatcher::Sift, PointMatcher::Flow];

    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            PointMatcher::Orb => "orb",
            PointMatcher::Sift => "sift",
            PointMatcher::Flow => "lk-flow",
        }
    }
}

/// Corresponding points of frames `a` and `b` with their detection boxes; the two durations are
/// the seconds spent finding points (both frames) and matching or tracking them.
pub fn corresponding_points(
    m: PointMatcher,
    a: &Gray,
    b: &Gray,
    boxes_a: &[BBox],
    boxes_b: &[BBox],
    opts: &FeatureOptions,
) -> Result<(Vec<Pt>, Vec<Pt>, f64, f64), GeomError> {
    let t0 = std::time::Instant::now();
    match m {
        PointMatcher::Orb => {
            let fa = extract(a, boxes_a, opts)?;
            let fb = extract(b, boxes_b, opts)?;
            let t1 = t0.elapsed().as_secs_f64();
            let (p, q) = matched_points(&fa, &fb, opts);
            Ok((p, q, t1, t0.elapsed().as_secs_f64() - t1))
        }
        PointMatcher::Sift => {
            let mut ws = SiftWorkspace::new();
            let cfg = SiftConfig {
                n_features: opts.keypoints,
                ..Default::default()
            };
            let mut feats = Vec::with_capacity(2);
            for (g, boxes) in [(a, boxes_a), (b, boxes_b)] {
                let img: Vec<f32> = g.data.iter().map(|&v| v as f32).collect();
                let f = sift_detect_and_compute(
                    &mut ws,
                    &img,
                    g.width,
                    g.height,
                    &cfg,
                    FirstOctave::Native,
                    usize::MAX,
                    false,
                )
                .map_err(|e| GeomError::Features(e.to_string()))?;
                let s = g.scale as f64;
                let (mut pts, mut desc) = (Vec::new(), Vec::new());
                for (i, k) in f.keypoints.iter().enumerate() {
                    let p = [k.x as f64 * s, k.y as f64 * s];
                    if !on_boxes(p, boxes, opts.box_margin) {
                        pts.push(p);
                        desc.extend_from_slice(&f.descriptors[i * DESCR_LEN..(i + 1) * DESCR_LEN]);
                    }
                }
                feats.push((pts, desc));
            }
            let t1 = t0.elapsed().as_secs_f64();
            let (pa, da) = &feats[0];
            let (pb, db) = &feats[1];
            let m = sift_match_descriptors(da, pa.len(), db, pb.len(), opts.ratio, true);
            let p = m.iter().map(|ij| pa[ij[0] as usize]).collect();
            let q = m.iter().map(|ij| pb[ij[1] as usize]).collect();
            Ok((p, q, t1, t0.elapsed().as_secs_f64() - t1))
        }
        PointMatcher::Flow => {
            let fa = extract(a, boxes_a, opts)?;
            let t1 = t0.elapsed().as_secs_f64();
            let s = a.scale as f64;
            let seeds: Vec<[f32; 2]> = fa
                .points
                .iter()
                .map(|p| [(p[0] / s) as f32, (p[1] / s) as f32])
                .collect();
            let ia = to_f32(a)?;
            let ib = to_f32(b)?;
            let params = PyrLKParams::default();
            let lk = |x: &Image<f32, 1>, y: &Image<f32, 1>, pts: &[[f32; 2]]| {
                calc_optical_flow_pyr_lk(x, y, pts, None, &params)
                    .map_err(|e| GeomError::Features(e.to_string()))
            };
            let fwd = lk(&ia, &ib, &seeds)?;
            let back = lk(&ib, &ia, &fwd.next_pts)?;
            let (mut p, mut q) = (Vec::new(), Vec::new());
            for (i, &o) in seeds.iter().enumerate() {
                let (n, r) = (fwd.next_pts[i], back.next_pts[i]);
                let fb = ((o[0] - r[0]).powi(2) + (o[1] - r[1]).powi(2)).sqrt();
                let qn = [n[0] as f64 * s, n[1] as f64 * s];
                if fwd.status[i] == 1
                    && back.status[i] == 1
                    && fb < 0.5
                    && !on_boxes(qn, boxes_b, opts.box_margin)
                {
                    p.push(fa.points[i]);
                    q.push(qn);
                }
            }
            Ok((p, q, t1, t0.elapsed().as_secs_f64() - t1))
        }
    }
}

fn to_f32(g: &Gray) -> Result<Image<f32, 1>, GeomError> {
    let data: Vec<f32> = g.data.iter().map(|&v| v as f32 / 255.0).collect();
    Image::from_size_slice(
        ImageSize {
            width: g.width,
            height: g.height,
        },
        &data,
    )
    .map_err(|e| GeomError::Features(e.to_string()))
}
