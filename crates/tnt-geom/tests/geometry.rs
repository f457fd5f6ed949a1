//! The estimators and the box predictor on synthetic scenes with known cameras.

use nalgebra::{Matrix3, Vector3};
use tnt_geom::fundamental::symmetric_error;
use tnt_geom::homography::transfer2;
use tnt_geom::predict::{epipolar_box, transfer_box, EpipolarOptions};
use tnt_geom::ransac::{ransac, Fundamental, Homography, RansacOptions};
use tnt_geom::{apply, estimate_pair, EstimateOptions, Mat3, MotionKind, Pt};
use tnt_mot::rng::Rng;
use tnt_mot::BBox;

const W: f64 = 960.0;
const H: f64 = 540.0;

fn k() -> Mat3 {
    Mat3::new(800.0, 0.0, W / 2.0, 0.0, 800.0, H / 2.0, 0.0, 0.0, 1.0)
}

fn rot(ax: f64, ay: f64, az: f64) -> Mat3 {
    *nalgebra::Rotation3::from_euler_angles(ax, ay, az).matrix()
}

fn project(r: &Mat3, t: &Vector3<f64>, x: &Vector3<f64>) -> Pt {
    let p = k() * (r * x + t);
    [p[0] / p[2], p[1] / p[2]]
}

fn skew(t: &Vector3<f64>) -> Mat3 {
    Matrix3::new(0.0, -t[2], t[1], t[2], 0.0, -t[0], -t[1], t[0], 0.0)
}

/// Points seen by camera 1 (identity) and camera 2 (`r`, `t`), with pixel noise and a fraction of
/// outliers (random second points); returns the points and which are inliers.
fn scene(
    r: &Mat3,
    t: &Vector3<f64>,
    n: usize,
    outliers: f64,
    noise: f64,
    planar: bool,
    seed: u64,
) -> (Vec<Pt>, Vec<Pt>, Vec<bool>) {
    let mut rng = Rng::new(seed);
    let (mut a, mut b, mut ok) = (vec![], vec![], vec![]);
    while a.len() < n {
        let z = if planar { 10.0 } else { rng.range(4.0, 30.0) };
        let x = Vector3::new(
            rng.range(-0.5, 0.5) * z * W / 800.0,
            rng.range(-0.5, 0.5) * z * H / 800.0,
            z,
        );
        let p1 = project(&Mat3::identity(), &Vector3::zeros(), &x);
        let mut p2 = project(r, t, &x);
        let out = rng.chance(outliers);
        if out {
            p2 = [rng.range(0.0, W), rng.range(0.0, H)];
        }
        let inside = |p: Pt| p[0] >= 0.0 && p[0] < W && p[1] >= 0.0 && p[1] < H;
        if !inside(p1) || !inside(p2) {
            continue;
        }
        a.push([p1[0] + noise * rng.normal(), p1[1] + noise * rng.normal()]);
        b.push([p2[0] + noise * rng.normal(), p2[1] + noise * rng.normal()]);
        ok.push(!out);
    }
    (a, b, ok)
}

fn true_f(r: &Mat3, t: &Vector3<f64>) -> Mat3 {
    let ki = k().try_inverse().unwrap();
    ki.transpose() * skew(t) * r * ki
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn fundamental_recovered_from_known_cameras_with_outliers() {
    let r = rot(0.01, -0.03, 0.005);
    let t = Vector3::new(0.6, 0.05, 0.2);
    let (a, b, ok) = scene(&r, &t, 400, 0.3, 0.3, false, 1);
    let fit = ransac::<Fundamental>(
        &a,
        &b,
        &RansacOptions {
            threshold: 1.0,
            ..Default::default()
        },
    )
    .unwrap();
    let truth = true_f(&r, &t);
    // Clean points of the true geometry lie on the estimated F's epipolar lines.
    let (c1, c2, _) = scene(&r, &t, 200, 0.0, 0.0, false, 2);
    let err = median(
        c1.iter()
            .zip(&c2)
            .map(|(p, q)| symmetric_error(&fit.model, *p, *q))
            .collect(),
    );
    let err_true = median(
        c1.iter()
            .zip(&c2)
            .map(|(p, q)| symmetric_error(&truth, *p, *q))
            .collect(),
    );
    assert!(err_true < 1e-6, "true F error {err_true}");
    assert!(err < 0.3, "median epipolar error of the estimate {err} px");
    // The outliers are found: at most a few mislabelled.
    let wrong = fit.inliers.iter().zip(&ok).filter(|(x, y)| x != y).count();
    assert!(wrong <= 20, "{wrong} of 400 mislabelled");
    // Reproducible for a seed.
    let again = ransac::<Fundamental>(
        &a,
        &b,
        &RansacOptions {
            threshold: 1.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(again.model, fit.model);
}

#[test]
fn homography_recovered_for_a_rotating_camera() {
    let r = rot(0.02, 0.04, 0.01);
    let (a, b, _) = scene(&r, &Vector3::zeros(), 300, 0.25, 0.3, false, 3);
    let fit = ransac::<Homography>(
        &a,
        &b,
        &RansacOptions {
            threshold: 2.0,
            ..Default::default()
        },
    )
    .unwrap();
    let truth = k() * r * k().try_inverse().unwrap();
    for p in [[0.0, 0.0], [W, 0.0], [0.0, H], [W, H], [W / 2.0, H / 2.0]] {
        let (q, e) = (apply(&fit.model, p).unwrap(), apply(&truth, p).unwrap());
        let d = transfer2(&Mat3::identity(), q, e).sqrt();
        assert!(d < 1.0, "corner {p:?} off by {d} px");
    }
}

#[test]
fn model_selection_tells_static_rotating_and_translating_cameras_apart() {
    let opts = EstimateOptions::default();
    let (a, b, _) = scene(
        &Mat3::identity(),
        &Vector3::zeros(),
        300,
        0.2,
        0.3,
        false,
        4,
    );
    assert_eq!(estimate_pair(&a, &b, W, H, &opts).kind, MotionKind::Static);
    let r = rot(0.0, 0.03, 0.0);
    let (a, b, _) = scene(&r, &Vector3::zeros(), 300, 0.2, 0.3, false, 5);
    let m = estimate_pair(&a, &b, W, H, &opts);
    assert_eq!(m.kind, MotionKind::Homography, "{m:?}");
    let (a, b, _) = scene(
        &rot(0.0, 0.01, 0.0),
        &Vector3::new(0.3, 0.0, 0.0),
        300,
        0.2,
        0.3,
        true,
        6,
    );
    assert_eq!(
        estimate_pair(&a, &b, W, H, &opts).kind,
        MotionKind::Homography,
        "a plane"
    );
    let (a, b, _) = scene(
        &rot(0.0, 0.01, 0.0),
        &Vector3::new(0.8, 0.05, 0.3),
        300,
        0.2,
        0.3,
        false,
        7,
    );
    let m = estimate_pair(&a, &b, W, H, &opts);
    assert_eq!(m.kind, MotionKind::Epipolar, "{m:?}");
    assert!(m.f.is_some());
    // Too few matches: unknown.
    assert_eq!(
        estimate_pair(&a[..10], &b[..10], W, H, &opts).kind,
        MotionKind::Unknown
    );
}

fn bbox_of(pts: &[Pt]) -> BBox {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in pts {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    }
    BBox::new(x0, y0, x1 - x0, y1 - y0)
}

#[test]
fn epipolar_box_moves_onto_the_epipolar_lines() {
    // Static upright rectangles (standing people, 0.6 x 1.8 m) 8 m away; the camera translates
    // sideways (horizontal epipolar lines) and tilts (everything shifts ~16 px vertically, across
    // the lines). With the unmoved box as prior, the predictor must recover the vertical shift (the
    // component the lines fix) and put every corner on its line; along the lines the prior decides.
    let r = rot(0.02, 0.0, 0.0);
    let t = Vector3::new(0.3, 0.0, 0.0);
    let f = true_f(&r, &t);
    for (i, cx) in [-2.0, -0.8, 0.7, 1.9].iter().enumerate() {
        let corners: Vec<Vector3<f64>> = [(0.0, 0.0), (0.6, 0.0), (0.0, 1.8), (0.6, 1.8)]
            .iter()
            .map(|(dx, dy)| Vector3::new(cx + dx, -0.9 + dy + 0.3 * i as f64, 8.0))
            .collect();
        let b1 = bbox_of(
            &corners
                .iter()
                .map(|x| project(&Mat3::identity(), &Vector3::zeros(), x))
                .collect::<Vec<_>>(),
        );
        let b2 = bbox_of(
            &corners
                .iter()
                .map(|x| project(&r, &t, x))
                .collect::<Vec<_>>(),
        );
        let p = epipolar_box(&f, &b1, &b1, &EpipolarOptions::default());
        let dy_prior = (b1.y + b1.h / 2.0 - (b2.y + b2.h / 2.0)).abs();
        let dy = (p.y + p.h / 2.0 - (b2.y + b2.h / 2.0)).abs();
        assert!(
            dy_prior > 10.0,
            "the tilt must move the box ({dy_prior} px)"
        );
        assert!(
            dy < 1.0,
            "box {i}: vertical error {dy} px (prior {dy_prior}); predicted {p:?}, true {b2:?}"
        );
        for (ax, ay) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            let l = tnt_geom::fundamental::line(&f, [b1.x + ax * b1.w, b1.y + ay * b1.h]);
            let q = [p.x + ax * p.w, p.y + ay * p.h];
            let d = (l[0] * q[0] + l[1] * q[1] + l[2]).abs() / l[0].hypot(l[1]);
            assert!(
                d < 1.0,
                "box {i} corner ({ax},{ay}) is {d} px off its epipolar line"
            );
        }
    }
}

#[test]
fn transfer_box_follows_a_homography() {
    let h = Mat3::new(1.1, 0.0, 20.0, 0.0, 1.1, -5.0, 0.0, 0.0, 1.0);
    let b = transfer_box(&h, &BBox::new(100.0, 50.0, 40.0, 80.0));
    let e = BBox::new(130.0, 50.0, 44.0, 88.0);
    assert!(
        (b.x - e.x).abs() < 1e-9
            && (b.y - e.y).abs() < 1e-9
            && (b.w - e.w).abs() < 1e-9
            && (b.h - e.h).abs() < 1e-9,
        "{b:?}"
    );
}
