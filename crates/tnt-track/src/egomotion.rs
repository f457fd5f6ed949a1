//! Camera motion estimated from the tracklets themselves, for sequences without images: every
//! frame-to-frame step of every tracklet votes for one global similarity `x' = s x + t` (robust
//! medians), the steps are chained into a stabilised coordinate frame, and the graph, edge costs and
//! gap interpolation work in that frame. A static camera yields the identity (see
//! [`CameraPath::estimate`]'s deadband), so static scenes are unchanged.

use tnt_mot::BBox;

use crate::motion::MotionModel;
use crate::tracklet::Tracklet;

/// Settings of [`CameraPath::estimate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EgoOptions {
    /// Tracklets that must span a frame step for it to get its own estimate.
    pub min_votes: usize,
    /// A median step below this many pixels means a static camera.
    pub deadband: f64,
    /// Estimate a zoom (scale) as well as a translation.
    pub scale: bool,
    /// Median-filter half window over steps (0 = off).
    pub smooth: usize,
    /// The least fraction of the tracklets' frame-to-frame motion the path must explain.
    pub min_explained: f64,
}

impl EgoOptions {
    /// The options a tracker configuration asks for.
    pub fn from_config(cfg: &crate::config::TrackerConfig) -> EgoOptions {
        EgoOptions {
            min_votes: cfg.ego_min_votes,
            deadband: cfg.ego_deadband,
            scale: cfg.ego_scale,
            smooth: cfg.ego_smooth,
            min_explained: cfg.ego_min_explained,
        }
    }
}

/// Per-frame maps from image coordinates to the stabilised frame: `stable = a * image + (bx, by)`.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraPath {
    /// Index `f` (1-based local frame): `(a, bx, by)`; index 0 unused.
    maps: Vec<(f64, f64, f64)>,
}

/// The median of a non-empty `v` (the mean of the middle two for an even count); sorts `v`.
pub(crate) fn median(v: &mut [f64]) -> f64 {
    v.sort_unstable_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

impl CameraPath {
    /// The identity path for `len` frames (a static camera).
    pub fn identity(len: u32) -> CameraPath {
        CameraPath {
            maps: vec![(1.0, 0.0, 0.0); len as usize + 2],
        }
    }

    /// A path from per-frame maps `(a, bx, by)` of local frames `1..=maps.len()`.
    pub fn from_maps(maps: &[(f64, f64, f64)]) -> CameraPath {
        let mut m = Vec::with_capacity(maps.len() + 2);
        m.push((1.0, 0.0, 0.0));
        m.extend_from_slice(maps);
        m.push(*maps.last().unwrap_or(&(1.0, 0.0, 0.0)));
        CameraPath { maps: m }
    }

    /// Whether every frame's map is the identity.
    pub fn is_identity(&self) -> bool {
        self.maps.iter().all(|&m| m == (1.0, 0.0, 0.0))
    }

    /// Estimates the path from tracklets covering frames `1..=len`. A step needs at least
    /// `opts.min_votes` tracklets spanning it; steps with fewer keep the previous step's motion
    /// (decayed); steps are median-filtered over `±opts.smooth` frames. When the median step moves
    /// the tracklets' centre of mass less than `opts.deadband` pixels, or when the path explains less
    /// than `opts.min_explained` of the tracklets' summed step lengths (people walking their own
    /// ways, not a camera moving them all alike), the camera is taken as static and the identity is
    /// returned.
    pub fn estimate(tracklets: &[Tracklet], len: u32, opts: &EgoOptions) -> CameraPath {
        let (min_votes, deadband) = (opts.min_votes, opts.deadband);
        let n = len as usize + 2;
        // Votes per step f-1 -> f: (scale, cx_prev, cy_prev, cx, cy).
        let mut votes: Vec<Vec<[f64; 5]>> = vec![Vec::new(); n];
        for t in tracklets {
            for k in 1..t.boxes.len() {
                let (p, q) = (&t.boxes[k - 1], &t.boxes[k]);
                let f = (t.start + k as u32) as usize;
                if f < n {
                    votes[f].push([
                        q.h / p.h,
                        p.x + p.w / 2.0,
                        p.y + p.h / 2.0,
                        q.x + q.w / 2.0,
                        q.y + q.h / 2.0,
                    ]);
                }
            }
        }
        // Step f: image_f = s * image_{f-1} + t.
        let mut steps = vec![(1.0f64, 0.0f64, 0.0f64); n];
        let mut buf = Vec::new();
        let mut prev = (1.0, 0.0, 0.0);
        for f in 2..n {
            let v = &votes[f];
            if v.len() >= min_votes {
                buf.clear();
                buf.extend(v.iter().map(|x| x[0].ln()));
                let s = if opts.scale {
                    median(&mut buf).exp()
                } else {
                    1.0
                };
                buf.clear();
                buf.extend(v.iter().map(|x| x[3] - s * x[1]));
                let tx = median(&mut buf);
                buf.clear();
                buf.extend(v.iter().map(|x| x[4] - s * x[2]));
                let ty = median(&mut buf);
                prev = (s, tx, ty);
            } else {
                prev = (1.0 + 0.5 * (prev.0 - 1.0), 0.5 * prev.1, 0.5 * prev.2);
            }
            steps[f] = prev;
        }
        if opts.smooth > 0 {
            let w = opts.smooth;
            let raw = steps.clone();
            for (f, step) in steps.iter_mut().enumerate().take(n).skip(2) {
                let lo = f.saturating_sub(w).max(2);
                let hi = (f + w).min(n - 1);
                let mut a: Vec<f64> = (lo..=hi).map(|g| raw[g].0).collect();
                let mut b: Vec<f64> = (lo..=hi).map(|g| raw[g].1).collect();
                let mut c: Vec<f64> = (lo..=hi).map(|g| raw[g].2).collect();
                *step = (median(&mut a), median(&mut b), median(&mut c));
            }
        }
        // Two tests, in one pass over the votes. Static camera: the typical step's displacement at
        // the tracklets' centre of mass is under the deadband. Coherence: a moving camera shifts
        // every tracklet alike, so the steps explain much of the tracklets' motion; people walking
        // their own ways leave most of it unexplained.
        let mut mags: Vec<f64> = Vec::new();
        let mut scales: Vec<f64> = Vec::new();
        let (mut raw, mut left) = (0.0f64, 0.0f64);
        for f in 2..n {
            let (s, tx, ty) = steps[f];
            for x in &votes[f] {
                raw += (x[3] - x[1]).hypot(x[4] - x[2]);
                left += (x[3] - s * x[1] - tx).hypot(x[4] - s * x[2] - ty);
            }
            if votes[f].len() >= min_votes {
                let (cx, cy) = votes[f]
                    .iter()
                    .fold((0.0, 0.0), |a, x| (a.0 + x[1], a.1 + x[2]));
                let m = votes[f].len() as f64;
                let (cx, cy) = (cx / m, cy / m);
                mags.push(((s - 1.0) * cx + tx).hypot((s - 1.0) * cy + ty));
                scales.push((s.ln()).abs());
            }
        }
        if mags.is_empty()
            || (median(&mut mags) < deadband
                && (!opts.scale || median(&mut scales) < deadband / 1000.0))
        {
            return CameraPath::identity(len);
        }
        let explained = if raw > 0.0 { 1.0 - left / raw } else { 0.0 };
        if explained < opts.min_explained {
            return CameraPath::identity(len);
        }
        // Chain: stable = A_f(image_f), A_1 = identity, A_f(x) = A_{f-1}((x - t_f) / s_f).
        let mut maps = vec![(1.0f64, 0.0f64, 0.0f64); n];
        for f in 2..n {
            let (a, bx, by) = maps[f - 1];
            let (s, tx, ty) = steps[f];
            maps[f] = (a / s, bx - a * tx / s, by - a * ty / s);
        }
        CameraPath { maps }
    }

    fn map(&self, f: u32) -> (f64, f64, f64) {
        let i = (f as usize).min(self.maps.len() - 1);
        self.maps[i]
    }

    /// A box of local frame `f` in the stabilised frame.
    pub fn to_stable(&self, f: u32, b: &BBox) -> BBox {
        let (a, bx, by) = self.map(f);
        BBox::new(a * b.x + bx, a * b.y + by, a * b.w, a * b.h)
    }

    /// A stabilised box back in the image coordinates of local frame `f`.
    pub fn to_image(&self, f: u32, b: &BBox) -> BBox {
        let (a, bx, by) = self.map(f);
        BBox::new((b.x - bx) / a, (b.y - by) / a, b.w / a, b.h / a)
    }

    /// The tracklets the graph, costs and clustering work on: `tracklets` itself for a static camera,
    /// else their stabilised copy.
    pub fn working<'a>(&self, tracklets: &'a [Tracklet]) -> std::borrow::Cow<'a, [Tracklet]> {
        if self.is_identity() {
            std::borrow::Cow::Borrowed(tracklets)
        } else {
            std::borrow::Cow::Owned(self.stabilise(tracklets))
        }
    }

    /// Tracklets with every box in the stabilised frame.
    pub fn stabilise(&self, tracklets: &[Tracklet]) -> Vec<Tracklet> {
        tracklets
            .iter()
            .map(|t| Tracklet {
                boxes: t
                    .boxes
                    .iter()
                    .enumerate()
                    .map(|(k, b)| self.to_stable(t.start + k as u32, b))
                    .collect(),
                ..t.clone()
            })
            .collect()
    }
}

/// A motion model that predicts in the stabilised frame of a [`CameraPath`]: the history is
/// stabilised, `inner` extrapolates it, and the prediction is mapped into the next frame's image.
pub struct Compensated<'a> {
    /// The predictor used in the stabilised frame.
    pub inner: &'a dyn MotionModel,
    /// The camera path.
    pub path: &'a CameraPath,
}

impl MotionModel for Compensated<'_> {
    fn predict(&self, history: &[BBox], frame: u32) -> BBox {
        // The last (at most 64) boxes, stabilised into a stack buffer: no allocation per prediction.
        let n = history.len().min(64);
        let recent = &history[history.len() - n..];
        let first = frame + 1 - n as u32;
        let mut h = [BBox::default(); 64];
        for (k, b) in recent.iter().enumerate() {
            h[k] = self.path.to_stable(first + k as u32, b);
        }
        let p = self.inner.predict(&h[..n], frame);
        self.path.to_image(frame + 1, &p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tracklet(start: u32, n: usize, x0: f64, vx: f64, pan: f64) -> Tracklet {
        Tracklet {
            start,
            boxes: (0..n)
                .map(|k| BBox::new(x0 + (vx - pan) * k as f64, 100.0, 40.0, 100.0))
                .collect(),
            scores: vec![1.0; n],
            sources: vec![0; n],
        }
    }

    #[test]
    fn a_pan_is_recovered_and_a_static_camera_is_the_identity() {
        // Five people walking at different speeds, the camera panning right by 6 px per frame.
        let ts: Vec<Tracklet> = (0..5)
            .map(|i| tracklet(1, 50, 200.0 * i as f64 + 300.0, i as f64 - 2.0, 6.0))
            .collect();
        let opts = EgoOptions {
            min_votes: 3,
            deadband: 0.5,
            scale: true,
            smooth: 0,
            min_explained: 0.5,
        };
        let path = CameraPath::estimate(&ts, 50, &opts);
        assert!(!path.is_identity());
        // The middle walker (vx = 0) stands still in the stabilised frame.
        let s = path.stabilise(&ts);
        let still = &s[2];
        assert!(
            (still.boxes[0].x - still.boxes[49].x).abs() < 1e-6,
            "{:?}",
            still.boxes[49]
        );
        let b = BBox::new(10.0, 20.0, 30.0, 40.0);
        let back = path.to_image(17, &path.to_stable(17, &b));
        assert!((back.x - b.x).abs() < 1e-9 && (back.h - b.h).abs() < 1e-9);

        let fixed: Vec<Tracklet> = (0..5)
            .map(|i| tracklet(1, 50, 200.0 * i as f64 + 300.0, i as f64 - 2.0, 0.0))
            .collect();
        assert!(CameraPath::estimate(&fixed, 50, &opts).is_identity());
        let smooth = EgoOptions {
            smooth: 3,
            scale: false,
            ..opts
        };
        assert!(!CameraPath::estimate(&ts, 50, &smooth).is_identity());
    }

    #[test]
    fn walkers_crossing_a_static_camera_are_not_taken_for_a_pan() {
        // Nine walk their own ways: the median step (1 px per frame) is over the deadband, but it
        // explains 3% of the motion.
        let vx = [-5.0, -4.0, -3.0, -2.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let ts: Vec<Tracklet> = (0..9)
            .map(|i| tracklet(1, 50, 200.0 * i as f64 + 300.0, vx[i], 0.0))
            .collect();
        let opts = EgoOptions {
            min_votes: 3,
            deadband: 0.5,
            scale: false,
            smooth: 0,
            min_explained: 0.05,
        };
        assert!(CameraPath::estimate(&ts, 50, &opts).is_identity());
        let lax = EgoOptions {
            min_explained: 0.0,
            ..opts
        };
        assert!(!CameraPath::estimate(&ts, 50, &lax).is_identity());
        // The same walkers under a 6 px pan: the path explains most of their motion.
        let panned: Vec<Tracklet> = (0..9)
            .map(|i| tracklet(1, 50, 200.0 * i as f64 + 300.0, vx[i], 6.0))
            .collect();
        assert!(!CameraPath::estimate(&panned, 50, &opts).is_identity());
    }
}
