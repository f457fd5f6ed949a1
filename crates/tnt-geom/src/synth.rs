//! A virtual moving camera over real frames: per frame a known transform `M_t` (source pixels to
//! output pixels) that pans back and forth, zooms, shakes and tilts (a small perspective term),
//! chosen by a seed and a speed; frames are resampled through it and boxes carried by it. Frames
//! warped from one image are related by homographies, so these sequences exercise compensation and
//! the degenerate case of the fundamental matrix.

use rayon::prelude::*;
use tnt_mot::rng::Rng;
use tnt_mot::BBox;

use crate::{apply, Mat3};

/// The virtual camera's motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualCamera {
    /// Pan speed in output pixels per frame (horizontal; vertical pans at 0.4 of it).
    pub speed: f64,
    /// Mean zoom (> 1: the output shows a part of the source frame).
    pub zoom: f64,
    /// Relative amplitude of the slow zoom oscillation.
    pub zoom_wobble: f64,
    /// Shake: standard deviation of the per-frame jitter as a fraction of `speed`.
    pub shake: f64,
    /// Perspective: how much the projective term scales the image edges (0.04 = ±4%).
    pub perspective: f64,
    /// Seed of the starting phases and the shake.
    pub seed: u64,
}

impl Default for VirtualCamera {
    fn default() -> Self {
        VirtualCamera {
            speed: 4.0,
            zoom: 1.5,
            zoom_wobble: 0.06,
            shake: 0.25,
            perspective: 0.03,
            seed: 0,
        }
    }
}

/// Position of a triangle wave bouncing in `[lo, hi]` after travelling `dist` from `lo`.
fn bounce(lo: f64, hi: f64, dist: f64) -> f64 {
    let span = (hi - lo).max(1e-9);
    let d = dist.rem_euclid(2.0 * span);
    if d <= span {
        lo + d
    } else {
        hi - (d - span)
    }
}

/// The transforms `M_t` (source to output pixels) of frames `1..=frames` (index 0 is frame 1) for a
/// `width` x `height` source shown at the same size.
pub fn camera_path(width: f64, height: f64, frames: usize, cam: &VirtualCamera) -> Vec<Mat3> {
    let mut rng = Rng::new(cam.seed);
    let z_min = cam.zoom * (1.0 - cam.zoom_wobble);
    let (hw, hh) = (width / (2.0 * z_min), height / (2.0 * z_min));
    let margin = 1.0 + cam.perspective;
    let (x_lo, x_hi) = (
        hw * margin + 0.01 * width,
        width - hw * margin - 0.01 * width,
    );
    let (y_lo, y_hi) = (
        hh * margin + 0.01 * height,
        height - hh * margin - 0.01 * height,
    );
    let src_speed = cam.speed / cam.zoom;
    let (px0, py0) = (
        rng.range(0.0, 2.0 * (x_hi - x_lo).max(0.0)),
        rng.range(0.0, 2.0 * (y_hi - y_lo).max(0.0)),
    );
    // 6.283, not TAU: the recorded benchmark scenes were drawn with this range.
    #[allow(clippy::approx_constant)]
    let (phase_z, phase_p) = (rng.range(0.0, 6.283), rng.range(0.0, 6.283));
    let period = (1200.0 / cam.speed.max(0.5)).max(60.0);
    let sigma = cam.shake * src_speed;
    let (mut ex, mut ey) = (0.0f64, 0.0f64);
    let lim = 0.01 * width.min(height);
    let mut out = Vec::with_capacity(frames);
    for i in 0..frames {
        let t = i as f64;
        ex = (0.7 * ex + sigma * rng.normal()).clamp(-lim, lim);
        ey = (0.7 * ey + sigma * rng.normal()).clamp(-lim, lim);
        let cx = bounce(x_lo, x_hi, px0 + src_speed * t) + ex;
        let cy = bounce(y_lo, y_hi, py0 + 0.4 * src_speed * t) + ey;
        let w = std::f64::consts::TAU * t / period;
        let z = cam.zoom * (1.0 + cam.zoom_wobble * (w + phase_z).sin());
        let pxv = cam.perspective * (0.7 * w + phase_p).sin() / (width / 2.0);
        let pyv = 0.5 * cam.perspective * (0.5 * w + phase_p).cos() / (height / 2.0);
        // M = T(out centre) · P · S(z) · T(-c)
        let tc = Mat3::new(1.0, 0.0, -cx, 0.0, 1.0, -cy, 0.0, 0.0, 1.0);
        let s = Mat3::new(z, 0.0, 0.0, 0.0, z, 0.0, 0.0, 0.0, 1.0);
        let p = Mat3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, pxv / z, pyv / z, 1.0);
        let to = Mat3::new(1.0, 0.0, width / 2.0, 0.0, 1.0, height / 2.0, 0.0, 0.0, 1.0);
        out.push(to * p * s * tc);
    }
    out
}

/// The relative transform from frame t to t+1 of a path: `M_{t+1} M_t⁻¹`.
pub fn relative(path: &[Mat3], t: usize) -> Option<Mat3> {
    Some(path[t + 1] * path[t].try_inverse()?)
}

/// The axis-aligned box around the four corners of `b` carried by `m`.
pub fn warp_box(m: &Mat3, b: &BBox) -> Option<BBox> {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in [
        [b.x, b.y],
        [b.x + b.w, b.y],
        [b.x, b.y + b.h],
        [b.x + b.w, b.y + b.h],
    ] {
        let q = apply(m, p)?;
        for k in 0..2 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    Some(BBox::new(lo[0], lo[1], hi[0] - lo[0], hi[1] - lo[1]))
}

/// `b` clipped to a `width` x `height` image, if at least `min_visible` of its area (and 4 pixels
/// each way) remains.
pub fn clip_visible(b: &BBox, width: f64, height: f64, min_visible: f64) -> Option<BBox> {
    let (x0, y0) = (b.x.max(0.0), b.y.max(0.0));
    let (x1, y1) = ((b.x + b.w).min(width), (b.y + b.h).min(height));
    let (w, h) = (x1 - x0, y1 - y0);
    if w < 4.0 || h < 4.0 || w * h < min_visible * b.w * b.h {
        return None;
    }
    Some(BBox::new(x0, y0, w, h))
}

/// The RGB source (`width` x `height`, packed) resampled through `m` (bilinear; black outside).
pub fn warp_image(src: &[u8], width: usize, height: usize, m: &Mat3) -> Vec<u8> {
    let inv = m.try_inverse().unwrap_or_else(Mat3::identity);
    let mut out = vec![0u8; src.len()];
    out.par_chunks_mut(3 * width)
        .enumerate()
        .for_each(|(y, row)| {
            for x in 0..width {
                let Some(s) = apply(&inv, [x as f64 + 0.5, y as f64 + 0.5]) else {
                    continue;
                };
                let (sx, sy) = (s[0] - 0.5, s[1] - 0.5);
                if sx < 0.0 || sy < 0.0 || sx > (width - 1) as f64 || sy > (height - 1) as f64 {
                    continue;
                }
                let (x0, y0) = (sx.floor() as usize, sy.floor() as usize);
                let (x1, y1) = ((x0 + 1).min(width - 1), (y0 + 1).min(height - 1));
                let (fx, fy) = ((sx - x0 as f64) as f32, (sy - y0 as f64) as f32);
                for c in 0..3 {
                    let p = |xx: usize, yy: usize| src[3 * (yy * width + xx) + c] as f32;
                    let top = p(x0, y0) * (1.0 - fx) + p(x1, y0) * fx;
                    let bot = p(x0, y1) * (1.0 - fx) + p(x1, y1) * fx;
                    row[3 * x + c] = (top * (1.0 - fy) + bot * fy + 0.5).min(255.0) as u8;
                }
            }
        });
    out
}
