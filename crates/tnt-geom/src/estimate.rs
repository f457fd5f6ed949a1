//! One camera-motion estimate per consecutive frame pair, with model selection: a static camera
//! (the identity explains the scene), a homography (pure rotation, zoom or a dominant plane: F is
//! ill-posed there), or a general motion with a fundamental matrix (plus the robust homography,
//! which still serves as a point-transfer prior).

use crate::homography::{corner_shift, transfer2};
use crate::ransac::{ransac, Fundamental, Homography, RansacOptions};
use crate::{Mat3, Pt};

/// Which model explains the frame pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MotionKind {
    /// Too few matches or no consistent model: predict without compensation.
    Unknown,
    /// The camera did not move.
    Static,
    /// A homography explains the scene (rotation, zoom, a dominant plane); F is degenerate.
    Homography,
    /// General motion: the fundamental matrix is well posed.
    Epipolar,
}

impl MotionKind {
    /// A stable one-byte code (for caches).
    pub fn code(self) -> u8 {
        match self {
            MotionKind::Unknown => 0,
            MotionKind::Static => 1,
            MotionKind::Homography => 2,
            MotionKind::Epipolar => 3,
        }
    }

    /// The kind of a [`MotionKind::code`].
    pub fn from_code(c: u8) -> Option<MotionKind> {
        Some(match c {
            0 => MotionKind::Unknown,
            1 => MotionKind::Static,
            2 => MotionKind::Homography,
            3 => MotionKind::Epipolar,
            _ => return None,
        })
    }

    /// A short lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            MotionKind::Unknown => "unknown",
            MotionKind::Static => "static",
            MotionKind::Homography => "homography",
            MotionKind::Epipolar => "epipolar",
        }
    }
}

/// The camera motion from frame t to t+1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairMotion {
    /// The selected model.
    pub kind: MotionKind,
    /// Point transfer t -> t+1 (the identity for static and unknown).
    pub h: Mat3,
    /// The fundamental matrix (`x_{t+1}ᵀ F x_t = 0`), when one was estimated.
    pub f: Option<Mat3>,
    /// Matched points.
    pub matches: u32,
    /// Inliers of the homography.
    pub h_inliers: u32,
    /// Inliers of F.
    pub f_inliers: u32,
}

impl PairMotion {
    /// Whether the camera moved (a homography or epipolar estimate).
    pub fn moves(&self) -> bool {
        matches!(self.kind, MotionKind::Homography | MotionKind::Epipolar)
    }

    /// The point transfer to use: `h` when the camera moved, else the identity.
    pub fn transfer(&self) -> Mat3 {
        if self.moves() {
            self.h
        } else {
            Mat3::identity()
        }
    }

    /// No estimate: the identity.
    pub fn unknown(matches: usize) -> PairMotion {
        PairMotion {
            kind: MotionKind::Unknown,
            h: Mat3::identity(),
            f: None,
            matches: matches as u32,
            h_inliers: 0,
            f_inliers: 0,
        }
    }

    /// A known homography `h` (not estimated: no matches), as a homography estimate.
    pub fn known(h: Mat3) -> PairMotion {
        PairMotion {
            kind: MotionKind::Homography,
            h,
            f: None,
            matches: 0,
            h_inliers: 0,
            f_inliers: 0,
        }
    }

    /// A known image translation by (`dx`, `dy`) pixels, as a homography estimate (synthetic
    /// cameras and tests).
    pub fn translation(dx: f64, dy: f64) -> PairMotion {
        PairMotion {
            matches: 100,
            h_inliers: 100,
            ..PairMotion::known(Mat3::new(1.0, 0.0, dx, 0.0, 1.0, dy, 0.0, 0.0, 1.0))
        }
    }
}

/// Settings of [`estimate_pair`]. Pixel thresholds are in full-resolution pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimateOptions {
    /// Fewer matches than this give [`MotionKind::Unknown`].
    pub min_matches: usize,
    /// Homography inlier threshold (transfer error).
    pub h_threshold: f64,
    /// Fundamental-matrix inlier threshold (Sampson distance).
    pub f_threshold: f64,
    /// The homography must explain at least this fraction of the matches to be used.
    pub min_inlier_ratio: f64,
    /// A homography moving no image corner more than this is a static camera.
    pub static_px: f64,
    /// F is taken as degenerate when the homography explains this fraction of F's inliers.
    pub degenerate_ratio: f64,
    /// RANSAC samples at most.
    pub max_iters: usize,
    /// RANSAC seed.
    pub seed: u64,
}

impl Default for EstimateOptions {
    fn default() -> Self {
        EstimateOptions {
            min_matches: 20,
            h_threshold: 3.0,
            f_threshold: 1.5,
            min_inlier_ratio: 0.25,
            static_px: 1.0,
            degenerate_ratio: 0.9,
            max_iters: 2000,
            seed: 0,
        }
    }
}

impl EstimateOptions {
    /// These options with pixel thresholds multiplied by `unit` (a frame's downscale factor).
    pub fn scaled(&self, unit: f64) -> EstimateOptions {
        EstimateOptions {
            h_threshold: self.h_threshold * unit,
            f_threshold: self.f_threshold * unit,
            static_px: self.static_px * unit,
            ..*self
        }
    }
}

/// The camera motion between two frames of `width` x `height` from matched points `p1 <-> p2`.
pub fn estimate_pair(
    p1: &[Pt],
    p2: &[Pt],
    width: f64,
    height: f64,
    opts: &EstimateOptions,
) -> PairMotion {
    let n = p1.len().min(p2.len());
    if n < opts.min_matches {
        return PairMotion::unknown(n);
    }
    let ro = |t: f64| RansacOptions {
        threshold: t,
        confidence: 0.999,
        max_iters: opts.max_iters,
        seed: opts.seed,
    };
    let hf = ransac::<Homography>(p1, p2, &ro(opts.h_threshold));
    let enough = |c: usize| c as f64 >= opts.min_inlier_ratio * n as f64;
    let mut out = PairMotion::unknown(n);
    if let Some(hf) = &hf {
        if enough(hf.count) {
            out.kind = MotionKind::Homography;
            out.h = hf.model;
            out.h_inliers = hf.count as u32;
            if corner_shift(&hf.model, width, height) < opts.static_px {
                out.kind = MotionKind::Static;
                out.h = Mat3::identity();
                return out;
            }
        }
    }
    if let Some(ff) = ransac::<Fundamental>(p1, p2, &ro(opts.f_threshold)) {
        if enough(ff.count) {
            out.f = Some(ff.model);
            out.f_inliers = ff.count as u32;
            let t2 = opts.h_threshold * opts.h_threshold;
            let explained = match (&hf, out.kind) {
                (Some(hf), MotionKind::Homography) => (0..n)
                    .filter(|&i| ff.inliers[i] && transfer2(&hf.model, p1[i], p2[i]) < t2)
                    .count(),
                _ => 0,
            };
            if (explained as f64) < opts.degenerate_ratio * ff.count as f64 {
                out.kind = MotionKind::Epipolar;
            }
        }
    }
    out
}
