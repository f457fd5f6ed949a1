//! tnt-geom against OpenCV (a test oracle in a throw-away venv, like the re-ID NumPy oracle): on real
//! consecutive moving-camera frames of MOT17-mini, our F's median symmetric epipolar error on
//! held-out matches is within 1.2x of `cv2.findFundamentalMat` (RANSAC) fitted on the same matches;
//! on frames warped by the virtual camera, our homography's transfer error is within 1.2x of
//! `cv2.findHomography` and the known transform is recovered.
//!
//! Needs `python3` with `cv2` (opencv-python), or `TNT_ORACLE_PYTHON` naming such a Python.

use std::path::PathBuf;
use std::process::Command;

use tnt_geom::features::{extract, matched_points, FeatureOptions};
use tnt_geom::frame::Gray;
use tnt_geom::fundamental::symmetric_error;
use tnt_geom::homography::transfer2;
use tnt_geom::ransac::{ransac, Fundamental, Homography, RansacOptions};
use tnt_geom::synth::{camera_path, relative, warp_image, VirtualCamera};
use tnt_geom::{apply, EstimateOptions, Mat3, Pt};
use tnt_mot::BBox;

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data")
}

fn python() -> String {
    let py = std::env::var("TNT_ORACLE_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&py)
        .args(["-c", "import cv2"])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(
        ok,
        "the OpenCV oracle needs `{py}` with cv2 (pip install opencv-python-headless, or set TNT_ORACLE_PYTHON)"
    );
    py
}

fn opencv(py: &str, kind: &str, thr: f64, p1: &[Pt], p2: &[Pt]) -> Mat3 {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("pts.txt");
    let mut s = format!("{kind} {thr}\n");
    for (a, b) in p1.iter().zip(p2) {
        s.push_str(&format!("{} {} {} {}\n", a[0], a[1], b[0], b[1]));
    }
    std::fs::write(&f, s).unwrap();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/oracle/opencv_geometry.py");
    let out = Command::new(py).arg(&script).arg(&f).output().unwrap();
    assert!(
        out.status.success(),
        "oracle failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Vec<f64> = String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(v.len(), 9, "oracle printed {v:?}");
    Mat3::new(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8])
}

fn boxes(seq: &std::path::Path, frame: u32) -> Vec<BBox> {
    let text = std::fs::read_to_string(seq.join("det/det.txt")).unwrap();
    text.lines()
        .filter_map(|l| {
            let c: Vec<f64> = l.split(',').filter_map(|v| v.trim().parse().ok()).collect();
            (c.len() >= 6 && c[0] as u32 == frame).then(|| BBox::new(c[2], c[3], c[4], c[5]))
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Every fourth match held out; the rest fit.
fn split(p1: &[Pt], p2: &[Pt]) -> [(Vec<Pt>, Vec<Pt>); 2] {
    let (mut fit, mut held) = ((vec![], vec![]), (vec![], vec![]));
    for (i, (a, b)) in p1.iter().zip(p2).enumerate() {
        let t = if i % 4 == 0 { &mut held } else { &mut fit };
        t.0.push(*a);
        t.1.push(*b);
    }
    [fit, held]
}

#[test]
fn fundamental_matrix_matches_opencv_on_real_moving_camera_frames() {
    let py = python();
    let opts = FeatureOptions::default();
    for name in ["MOT17-10-FRCNN", "MOT17-11-FRCNN", "MOT17-13-FRCNN"] {
        let seq = data().join("MOT17-mini/train").join(name);
        let (mut ours, mut theirs) = (vec![], vec![]);
        for t in [1u32, 3] {
            let g1 = Gray::load(&seq.join(format!("img1/{t:06}.jpg")), opts.max_width).unwrap();
            let g2 =
                Gray::load(&seq.join(format!("img1/{:06}.jpg", t + 1)), opts.max_width).unwrap();
            let f1 = extract(&g1, &boxes(&seq, t), &opts).unwrap();
            let f2 = extract(&g2, &boxes(&seq, t + 1), &opts).unwrap();
            let (p1, p2) = matched_points(&f1, &f2, &opts);
            assert!(p1.len() >= 100, "{name} {t}: only {} matches", p1.len());
            let [fit, held] = split(&p1, &p2);
            let thr = EstimateOptions::default().f_threshold * g1.scale as f64;
            let ro = RansacOptions {
                threshold: thr,
                ..Default::default()
            };
            let f = ransac::<Fundamental>(&fit.0, &fit.1, &ro).unwrap().model;
            let cv = opencv(&py, "F", thr, &fit.0, &fit.1);
            for (a, b) in held.0.iter().zip(&held.1) {
                ours.push(symmetric_error(&f, *a, *b));
                theirs.push(symmetric_error(&cv, *a, *b));
            }
        }
        let (mo, mc) = (median(ours), median(theirs));
        eprintln!(
            "{name}: median held-out symmetric epipolar error: tnt {mo:.3} px, OpenCV {mc:.3} px"
        );
        assert!(
            mo <= 1.2 * mc,
            "{name}: tnt {mo:.3} px vs OpenCV {mc:.3} px"
        );
    }
}

#[test]
fn homography_matches_opencv_and_recovers_the_known_transform_on_warped_frames() {
    let py = python();
    let seq = data().join("MOT15/train/PETS09-S2L1");
    let src = image::open(seq.join("img1/000100.jpg")).unwrap().to_rgb8();
    let (w, h) = (src.width() as usize, src.height() as usize);
    let opts = FeatureOptions::default();
    for speed in [2.0, 10.0] {
        let cam = VirtualCamera {
            speed,
            ..Default::default()
        };
        let path = camera_path(w as f64, h as f64, 40, &cam);
        // The same real frame seen by the virtual camera at frames 30 and 31.
        let a = warp_image(src.as_raw(), w, h, &path[30]);
        let b = warp_image(src.as_raw(), w, h, &path[31]);
        let ga = Gray::from_rgb(&a, w, h, opts.max_width);
        let gb = Gray::from_rgb(&b, w, h, opts.max_width);
        let fa = extract(&ga, &[], &opts).unwrap();
        let fb = extract(&gb, &[], &opts).unwrap();
        let (p1, p2) = matched_points(&fa, &fb, &opts);
        assert!(p1.len() >= 100, "speed {speed}: only {} matches", p1.len());
        let [fit, held] = split(&p1, &p2);
        let thr = EstimateOptions::default().h_threshold;
        let ro = RansacOptions {
            threshold: thr,
            ..Default::default()
        };
        let ours = ransac::<Homography>(&fit.0, &fit.1, &ro).unwrap().model;
        let cv = opencv(&py, "H", thr, &fit.0, &fit.1);
        let err = |m: &Mat3| {
            median(
                held.0
                    .iter()
                    .zip(&held.1)
                    .map(|(p, q)| transfer2(m, *p, *q).sqrt())
                    .collect(),
            )
        };
        let (eo, ec) = (err(&ours), err(&cv));
        eprintln!(
            "speed {speed}: median held-out transfer error: tnt {eo:.3} px, OpenCV {ec:.3} px"
        );
        assert!(
            eo <= 1.2 * ec,
            "speed {speed}: tnt {eo:.3} px vs OpenCV {ec:.3} px"
        );
        // The known relative transform M_31 M_30^-1, on a grid over the frame.
        let truth = relative(&path, 30).unwrap();
        let mut worst: f64 = 0.0;
        for gx in 0..=4 {
            for gy in 0..=4 {
                let p = [
                    w as f64 * (0.1 + 0.2 * gx as f64),
                    h as f64 * (0.1 + 0.2 * gy as f64),
                ];
                let (q, e) = (apply(&ours, p).unwrap(), apply(&truth, p).unwrap());
                worst = worst.max(((q[0] - e[0]).powi(2) + (q[1] - e[1]).powi(2)).sqrt());
            }
        }
        eprintln!(
            "speed {speed}: worst grid-point error against the known transform {worst:.3} px"
        );
        assert!(
            worst < 1.0,
            "speed {speed}: the known transform is missed by {worst:.3} px"
        );
    }
}
