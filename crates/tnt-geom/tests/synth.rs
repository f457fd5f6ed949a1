//! The virtual moving camera: frames and boxes are carried by the same known transform.

use tnt_geom::synth::{camera_path, relative, warp_box, warp_image, VirtualCamera};
use tnt_geom::{apply, estimate_pair, EstimateOptions, MotionKind};
use tnt_mot::BBox;

#[test]
fn a_warped_rectangle_lands_in_its_warped_box() {
    let (w, h) = (320usize, 240usize);
    let rect = BBox::new(100.0, 60.0, 40.0, 90.0);
    let mut src = vec![0u8; 3 * w * h];
    for y in 60..150 {
        for x in 100..140 {
            src[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&[255, 255, 255]);
        }
    }
    let cam = VirtualCamera {
        speed: 6.0,
        seed: 3,
        ..Default::default()
    };
    let path = camera_path(w as f64, h as f64, 60, &cam);
    for t in [0usize, 17, 59] {
        let out = warp_image(&src, w, h, &path[t]);
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        for y in 0..h {
            for x in 0..w {
                if out[3 * (y * w + x)] > 127 {
                    x0 = x0.min(x);
                    y0 = y0.min(y);
                    x1 = x1.max(x + 1);
                    y1 = y1.max(y + 1);
                }
            }
        }
        let b = warp_box(&path[t], &rect).unwrap();
        for (got, want) in [(x0, b.x), (y0, b.y), (x1, b.x + b.w), (y1, b.y + b.h)] {
            assert!(
                (got as f64 - want).abs() <= 1.0,
                "frame {t}: image edge {got} vs box edge {want:.2}"
            );
        }
    }
}

#[test]
fn the_path_moves_at_the_asked_speed_and_its_relative_transforms_are_homographies() {
    let cam = VirtualCamera {
        speed: 8.0,
        ..Default::default()
    };
    let path = camera_path(768.0, 576.0, 200, &cam);
    let c = [384.0, 288.0];
    let mut total = 0.0;
    for t in 0..199 {
        let r = relative(&path, t).unwrap();
        let q = apply(&r, c).unwrap();
        total += ((q[0] - c[0]).powi(2) + (q[1] - c[1]).powi(2)).sqrt();
        // Exact correspondences from a relative transform are recognised as a homography.
        if t == 50 {
            let p1: Vec<[f64; 2]> = (0..60)
                .map(|i| [20.0 + 12.0 * i as f64, 30.0 + 8.5 * ((i * 7) % 60) as f64])
                .collect();
            let p2: Vec<[f64; 2]> = p1.iter().map(|p| apply(&r, *p).unwrap()).collect();
            let m = estimate_pair(&p1, &p2, 768.0, 576.0, &EstimateOptions::default());
            assert_eq!(m.kind, MotionKind::Homography, "{m:?}");
        }
    }
    let mean = total / 199.0;
    assert!(
        mean > 6.0 && mean < 14.0,
        "mean image-centre motion {mean:.2} px/frame for speed 8"
    );
    // Same seed, same path; another seed, another path.
    assert_eq!(path, camera_path(768.0, 576.0, 200, &cam));
    assert_ne!(
        path,
        camera_path(768.0, 576.0, 200, &VirtualCamera { seed: 1, ..cam })
    );
}
