//! Image-based camera motion in tracklet generation: the per-frame-pair estimates of `tnt-geom`
//! behind the [`MotionModel`] seam. A track's recent boxes are carried into the current frame by the
//! chained homographies, extrapolated there by constant velocity (the object's own motion), and the
//! result is carried into the next frame by that pair's homography or, for a general camera motion,
//! placed on the epipolar lines by the paper's predictor (Eq. 3) with the homography transfer as prior.

use serde::{Deserialize, Serialize};
use tnt_geom::predict::{epipolar_box, transfer_box, EpipolarOptions};
use tnt_geom::{Mat3, MotionKind, PairMotion};
use tnt_mot::BBox;

use crate::egomotion::CameraPath;
use crate::motion::{ConstantVelocity, MotionModel};

/// Which camera-motion compensation tracklet generation uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotionMode {
    /// Per frame pair, what the estimate found: nothing for a static camera, the homography when F is
    /// degenerate, the epipolar predictor otherwise; without images, camera motion estimated from
    /// the tracklets (`ego_motion`).
    Auto,
    /// The epipolar predictor wherever an F was estimated (even where a homography explains the pair).
    Epipolar,
    /// Homography transfer only.
    Homography,
    /// No compensation at all: constant velocity in image coordinates (neither images nor
    /// `ego_motion` from tracklets are used).
    Velocity,
}

impl MotionMode {
    /// The mode's name as written in configs.
    pub fn name(self) -> &'static str {
        match self {
            MotionMode::Auto => "auto",
            MotionMode::Epipolar => "epipolar",
            MotionMode::Homography => "homography",
            MotionMode::Velocity => "velocity",
        }
    }
}

/// Constant velocity compensated by image-based camera motion.
pub struct CameraModel<'a> {
    /// `steps[k]`: the motion from local frame `k + 1` to `k + 2`.
    pub steps: &'a [PairMotion],
    /// Which compensation to apply.
    pub mode: MotionMode,
    /// The object's own motion, extrapolated in the current frame's coordinates.
    pub velocity: ConstantVelocity,
    /// Weights of the epipolar predictor.
    pub epipolar: EpipolarOptions,
}

impl CameraModel<'_> {
    fn step(&self, frame: u32) -> Option<&PairMotion> {
        frame
            .checked_sub(1)
            .and_then(|k| self.steps.get(k as usize))
    }

    /// The homography of the step from `frame` to `frame + 1` (the identity where none applies).
    fn h(&self, frame: u32) -> Mat3 {
        self.step(frame)
            .map_or_else(Mat3::identity, PairMotion::transfer)
    }
}

impl MotionModel for CameraModel<'_> {
    fn predict(&self, history: &[BBox], frame: u32) -> BBox {
        let n = history.len().min(self.velocity.frames + 1).min(64);
        let recent = &history[history.len() - n..];
        // Carry the recent boxes into the coordinates of `frame`: box at frame - j by
        // H_{frame-1} ... H_{frame-j}.
        let mut h = [BBox::default(); 64];
        h[n - 1] = recent[n - 1];
        let mut m = Mat3::identity();
        for j in 1..n {
            let f = frame - j as u32;
            m *= self.h(f);
            h[n - 1 - j] = transfer_box(&m, &recent[n - 1 - j]);
        }
        let own = self.velocity.predict(&h[..n], frame);
        let Some(step) = self.step(frame) else {
            return own;
        };
        let use_f = match self.mode {
            MotionMode::Velocity => return own,
            MotionMode::Homography => false,
            MotionMode::Epipolar => step.f.is_some(),
            MotionMode::Auto => step.kind == MotionKind::Epipolar,
        };
        let moved = if step.moves() {
            transfer_box(&step.h, &own)
        } else {
            own
        };
        match (use_f, step.f) {
            (true, Some(f)) => epipolar_box(&f, &own, &moved, &self.epipolar),
            _ => moved,
        }
    }
}

/// Whether any step moves the camera.
pub fn camera_moves(steps: &[PairMotion]) -> bool {
    steps.iter().any(PairMotion::moves)
}

/// The stabilised frame of local frames `1..=len` from the steps' homographies: each frame's chained
/// homography to frame 1, approximated by a similarity at the image centre (what the graph, the edge
/// costs and gap interpolation need: a zoom and a shift per frame).
pub fn stabilised_path(steps: &[PairMotion], len: u32, image: (f64, f64)) -> CameraPath {
    let c = [image.0 / 2.0, image.1 / 2.0];
    let mut g = Mat3::identity(); // frame f -> frame 1
    let mut maps = Vec::with_capacity(len as usize);
    maps.push((1.0, 0.0, 0.0));
    for f in 1..len {
        let h = steps
            .get(f as usize - 1)
            .map_or_else(Mat3::identity, PairMotion::transfer);
        if let Some(inv) = h.try_inverse() {
            g *= inv;
        }
        let map = |p: [f64; 2]| tnt_geom::apply(&g, p).unwrap_or(p);
        let (o, dx, dy) = (map(c), map([c[0] + 1.0, c[1]]), map([c[0], c[1] + 1.0]));
        let jac = ((dx[0] - o[0]) * (dy[1] - o[1]) - (dx[1] - o[1]) * (dy[0] - o[0])).abs();
        let a = jac.sqrt().max(1e-6);
        maps.push((a, o[0] - a * c[0], o[1] - a * c[1]));
    }
    CameraPath::from_maps(&maps)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shift(dx: f64) -> PairMotion {
        PairMotion::translation(dx, 0.0)
    }

    #[test]
    fn a_pan_is_compensated_and_the_own_motion_kept() {
        // The camera pans so the scene moves 10 px left per frame; the person walks 2 px right per
        // frame in the scene, so in the image it moves 8 px left per frame.
        let steps: Vec<PairMotion> = (0..10).map(|_| shift(-10.0)).collect();
        let hist: Vec<BBox> = (0..5)
            .map(|k| BBox::new(500.0 - 8.0 * k as f64, 100.0, 40.0, 90.0))
            .collect();
        let m = CameraModel {
            steps: &steps,
            mode: MotionMode::Auto,
            velocity: ConstantVelocity { frames: 5 },
            epipolar: EpipolarOptions::default(),
        };
        let p = m.predict(&hist, 5);
        assert!((p.x - (500.0 - 8.0 * 5.0)).abs() < 1e-6, "{p:?}");
        // A static camera gives plain constant velocity.
        let still: Vec<PairMotion> = (0..10).map(|_| PairMotion::unknown(0)).collect();
        let s = CameraModel { steps: &still, ..m };
        let v = ConstantVelocity { frames: 5 }.predict(&hist, 5);
        assert_eq!(s.predict(&hist, 5), v);
        // The stabilised path undoes the pan.
        let path = stabilised_path(&steps, 11, (768.0, 576.0));
        let b = path.to_stable(4, &BBox::new(100.0, 0.0, 10.0, 10.0));
        assert!((b.x - 130.0).abs() < 1e-6, "{b:?}");
    }
}
