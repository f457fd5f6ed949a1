//! The matchers ORB was measured against (SIFT, LK flow) find true correspondences: on a real frame
//! shifted by a known sub-pixel translation, and points on detection boxes are dropped.

use std::path::PathBuf;

use tnt_geom::alternatives::{corresponding_points, PointMatcher};
use tnt_geom::features::FeatureOptions;
use tnt_geom::frame::Gray;
use tnt_geom::synth::warp_image;
use tnt_geom::Mat3;
use tnt_mot::BBox;

#[test]
fn every_matcher_recovers_a_known_shift_and_skips_boxes() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/MOT15/train/PETS09-S2L1/img1/000001.jpg");
    let src = image::open(path).unwrap().to_rgb8();
    let (w, h) = (src.width() as usize, src.height() as usize);
    let (dx, dy) = (3.4, -1.7);
    let m = Mat3::new(1.0, 0.0, dx, 0.0, 1.0, dy, 0.0, 0.0, 1.0);
    let moved = warp_image(src.as_raw(), w, h, &m);
    let opts = FeatureOptions::default();
    let a = Gray::from_rgb(src.as_raw(), w, h, opts.max_width);
    let b = Gray::from_rgb(&moved, w, h, opts.max_width);
    let boxes = [BBox::new(300.0, 100.0, 200.0, 300.0)];
    for m in PointMatcher::ALL {
        let (p, q, _, _) = corresponding_points(m, &a, &b, &boxes, &[], &opts).unwrap();
        assert!(p.len() >= 100, "{}: {} matches", m.name(), p.len());
        let mut err: Vec<f64> = p
            .iter()
            .zip(&q)
            .map(|(p, q)| ((q[0] - p[0] - dx).powi(2) + (q[1] - p[1] - dy).powi(2)).sqrt())
            .collect();
        err.sort_by(f64::total_cmp);
        let med = err[err.len() / 2];
        eprintln!(
            "{}: {} matches, median shift error {med:.3} px",
            m.name(),
            p.len()
        );
        // ORB points sit on whole pixels (of the pyramid level), so a fractional shift costs it
        // about half a pixel; SIFT and flow localise below a pixel.
        let bound = if m == PointMatcher::Orb { 0.8 } else { 0.3 };
        assert!(med < bound, "{}: median shift error {med:.3} px", m.name());
        assert!(
            p.iter()
                .all(|p| !(p[0] >= 280.0 && p[0] <= 520.0 && p[1] >= 70.0 && p[1] <= 430.0)),
            "{}: a point on the box",
            m.name()
        );
    }
}
