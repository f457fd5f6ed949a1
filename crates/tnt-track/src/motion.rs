//! Box prediction from one frame to the next. [`MotionModel`] is the seam where camera-motion
//! compensation (the epipolar predictor) plugs in; [`ConstantVelocity`] is the original default.

use tnt_mot::BBox;

/// Predicts where a tracklet's box will be in the next frame.
pub trait MotionModel: Sync {
    /// Given the tracklet's last boxes (oldest first, the last at `frame`), predict the box at `frame + 1`.
    fn predict(&self, history: &[BBox], frame: u32) -> BBox;
}

/// Least-squares line through `(i, v_i)`: `(mean i, mean v, slope)`; slope 0 for fewer than two values.
pub fn line_fit(values: &[f64]) -> (f64, f64, f64) {
    let n = values.len() as f64;
    if values.len() < 2 {
        return (0.0, values.first().copied().unwrap_or(0.0), 0.0);
    }
    let mx = (n - 1.0) / 2.0;
    let my = values.iter().sum::<f64>() / n;
    let mut sxy = 0.0;
    let mut sxx = 0.0;
    for (i, v) in values.iter().enumerate() {
        let dx = i as f64 - mx;
        sxy += dx * (v - my);
        sxx += dx * dx;
    }
    (mx, my, sxy / sxx)
}

/// Least-squares line through `(i, v_i)`, evaluated at `x`.
pub fn line_fit_at(values: &[f64], x: f64) -> f64 {
    let (mx, my, slope) = line_fit(values);
    if values.len() < 2 {
        return my;
    }
    my + slope * (x - mx)
}

/// Constant-velocity extrapolation of centre and size over the last `frames + 1` boxes (reference 6.2).
#[derive(Debug, Clone, Copy)]
pub struct ConstantVelocity {
    /// History frames besides the current one.
    pub frames: usize,
}

impl MotionModel for ConstantVelocity {
    fn predict(&self, history: &[BBox], _frame: u32) -> BBox {
        let k = history.len().min(self.frames + 1);
        let h = &history[history.len() - k..];
        if k == 1 {
            return h[0];
        }
        let mut buf = [0.0f64; 64];
        let mut fit = |f: &dyn Fn(&BBox) -> f64| {
            for (i, b) in h.iter().enumerate().take(64) {
                buf[i] = f(b);
            }
            line_fit_at(&buf[..k.min(64)], k as f64)
        };
        let cx = fit(&|b| b.x + b.w / 2.0);
        let cy = fit(&|b| b.y + b.h / 2.0);
        let w = fit(&|b| b.w).max(1.0);
        let hh = fit(&|b| b.h).max(1.0);
        BBox::new(cx - w / 2.0, cy - hh / 2.0, w, hh)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrapolates_a_line() {
        let hist: Vec<BBox> = (0..4)
            .map(|i| BBox::new(10.0 * i as f64, 5.0, 10.0, 20.0))
            .collect();
        let p = ConstantVelocity { frames: 5 }.predict(&hist, 4);
        assert!(
            (p.x - 40.0).abs() < 1e-9 && (p.y - 5.0).abs() < 1e-9,
            "{p:?}"
        );
        let one = ConstantVelocity { frames: 5 }.predict(&hist[..1], 1);
        assert_eq!(one, hist[0]);
    }
}
