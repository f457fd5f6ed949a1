//! Detection crops: clip a box to the image, resize it to 128x64 by bilinear sampling (pixel
//! centres aligned, as OpenCV's `INTER_LINEAR`, which DeepSORT's extractor uses), and normalise with
//! the ImageNet mean and standard deviation into the network's channel-major layout.

use crate::weights::{CROP_H, CROP_W};

/// ImageNet channel means (RGB, on 0..1 values).
pub const MEAN: [f32; 3] = [0.485, 0.456, 0.406];
/// ImageNet channel standard deviations.
pub const STD: [f32; 3] = [0.229, 0.224, 0.225];
/// Floats per crop (`3 x 128 x 64`).
pub const CROP_LEN: usize = 3 * CROP_H * CROP_W;

/// The integer pixel rectangle `[x0, x1) x [y0, y1)` of a box clipped to a `w x h` image; never
/// empty (a box outside the image becomes the one nearest border pixel).
pub fn clip_rect(x: f64, y: f64, bw: f64, bh: f64, w: u32, h: u32) -> (u32, u32, u32, u32) {
    let clamp = |v: f64, hi: u32| -> u32 {
        if v.is_nan() {
            0
        } else {
            v.clamp(0.0, hi as f64) as u32
        }
    };
    let x0 = clamp(x.floor(), w.saturating_sub(1));
    let y0 = clamp(y.floor(), h.saturating_sub(1));
    let x1 = clamp((x + bw).ceil(), w).max(x0 + 1);
    let y1 = clamp((y + bh).ceil(), h).max(y0 + 1);
    (x0, y0, x1, y1)
}

/// Writes the normalised 3x128x64 crop of box (`x`, `y`, `bw`, `bh`) from an RGB8 image of size
/// `w x h` (row-major, 3 bytes per pixel) into `out` (length [`CROP_LEN`]).
pub fn crop_into(rgb: &[u8], w: u32, h: u32, bbox: (f64, f64, f64, f64), out: &mut [f32]) {
    assert_eq!(out.len(), CROP_LEN, "crop buffer size");
    assert_eq!(
        rgb.len(),
        (w as usize) * (h as usize) * 3,
        "image buffer size"
    );
    let (x0, y0, x1, y1) = clip_rect(bbox.0, bbox.1, bbox.2, bbox.3, w, h);
    let (cw, ch) = ((x1 - x0) as f32, (y1 - y0) as f32);
    let (sx, sy) = (cw / CROP_W as f32, ch / CROP_H as f32);
    // Horizontal taps are the same for every row.
    let mut xt = [(0usize, 0usize, 0.0f32); CROP_W];
    for (j, t) in xt.iter_mut().enumerate() {
        let fx = ((j as f32 + 0.5) * sx - 0.5).clamp(0.0, cw - 1.0);
        let i0 = fx.floor() as usize;
        let i1 = (i0 + 1).min((x1 - x0) as usize - 1);
        *t = (x0 as usize + i0, x0 as usize + i1, fx - i0 as f32);
    }
    let stride = w as usize * 3;
    let plane = CROP_H * CROP_W;
    let scale: [f32; 3] = std::array::from_fn(|c| 1.0 / (255.0 * STD[c]));
    let shift: [f32; 3] = std::array::from_fn(|c| MEAN[c] / STD[c]);
    for i in 0..CROP_H {
        let fy = ((i as f32 + 0.5) * sy - 0.5).clamp(0.0, ch - 1.0);
        let r0 = fy.floor() as usize;
        let r1 = (r0 + 1).min((y1 - y0) as usize - 1);
        let wy = fy - r0 as f32;
        let row0 = &rgb[(y0 as usize + r0) * stride..][..stride];
        let row1 = &rgb[(y0 as usize + r1) * stride..][..stride];
        for (j, &(a, b, wx)) in xt.iter().enumerate() {
            for c in 0..3 {
                let p = |row: &[u8], col: usize| row[col * 3 + c] as f32;
                let top = p(row0, a) + (p(row0, b) - p(row0, a)) * wx;
                let bot = p(row1, a) + (p(row1, b) - p(row1, a)) * wx;
                let v = top + (bot - top) * wy;
                out[c * plane + i * CROP_W + j] = v * scale[c] - shift[c];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_at_borders_and_outside() {
        assert_eq!(clip_rect(10.2, 5.0, 20.0, 30.5, 100, 50), (10, 5, 31, 36));
        // Left/top outside, right/bottom beyond the image.
        assert_eq!(
            clip_rect(-5.0, -3.0, 200.0, 100.0, 100, 50),
            (0, 0, 100, 50)
        );
        // Entirely right of the image: the last column.
        assert_eq!(
            clip_rect(150.0, 10.0, 20.0, 20.0, 100, 50),
            (99, 10, 100, 30)
        );
        // Entirely above: the first row.
        assert_eq!(clip_rect(10.0, -80.0, 20.0, 20.0, 100, 50), (10, 0, 30, 1));
        // Degenerate sizes and NaN still give one pixel.
        assert_eq!(clip_rect(3.0, 4.0, 0.0, 0.0, 100, 50), (3, 4, 4, 5));
        assert_eq!(clip_rect(f64::NAN, 4.0, 5.0, 5.0, 100, 50).0, 0);
    }

    #[test]
    fn a_uniform_box_gives_the_normalised_colour_and_borders_do_not_leak() {
        // 40x20 image: left half red (200,0,0), right half blue (0,0,100).
        let (w, h) = (40u32, 20u32);
        let mut img = vec![0u8; (w * h * 3) as usize];
        for y in 0..h {
            for x in 0..w {
                let p = ((y * w + x) * 3) as usize;
                if x < 20 {
                    img[p] = 200;
                } else {
                    img[p + 2] = 100;
                }
            }
        }
        let mut out = vec![0.0f32; CROP_LEN];
        // A box over the red half that sticks out of the top-left corner.
        crop_into(&img, w, h, (-10.0, -10.0, 30.0, 40.0), &mut out);
        let plane = CROP_H * CROP_W;
        let red = (200.0 / 255.0 - MEAN[0]) / STD[0];
        let zero_b = -MEAN[2] / STD[2];
        assert!(out[..plane].iter().all(|&v| (v - red).abs() < 1e-4));
        assert!(out[2 * plane..].iter().all(|&v| (v - zero_b).abs() < 1e-4));
        // A box over the blue half reaching beyond the right border.
        crop_into(&img, w, h, (20.0, 0.0, 50.0, 20.0), &mut out);
        let blue = (100.0 / 255.0 - MEAN[2]) / STD[2];
        assert!(out[2 * plane..].iter().all(|&v| (v - blue).abs() < 1e-4));
    }
}
