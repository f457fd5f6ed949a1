//! Grey frames for feature extraction: decoded once, converted to luma and downscaled by an integer
//! factor so the long side fits a budget (features are found faster on fewer pixels; points are
//! reported back in full-resolution coordinates).

use std::path::Path;

use crate::GeomError;

/// An 8-bit grey image with the factor it was downscaled by.
#[derive(Debug, Clone)]
pub struct Gray {
    /// Width in pixels (after downscaling).
    pub width: usize,
    /// Height in pixels (after downscaling).
    pub height: usize,
    /// Row-major pixels.
    pub data: Vec<u8>,
    /// Full-resolution pixels per pixel here (1 = not downscaled).
    pub scale: usize,
    /// Width and height of the frame before downscaling.
    pub full: (usize, usize),
}

impl Gray {
    /// A grey image from RGB pixels, box-downscaled by the smallest integer factor that brings the
    /// width to at most `max_width` (0 = no limit).
    pub fn from_rgb(rgb: &[u8], width: usize, height: usize, max_width: usize) -> Gray {
        let k = if max_width == 0 {
            1
        } else {
            width.div_ceil(max_width).max(1)
        };
        let (w, h) = (width / k, height / k);
        if k == 1 {
            return Gray {
                width: w,
                height: h,
                data: luma(&rgb[..3 * w * h]),
                scale: 1,
                full: (width, height),
            };
        }
        let mut data = vec![0u8; w * h];
        let norm = 1.0 / (k * k) as f32;
        for y in 0..h {
            for x in 0..w {
                let mut acc = 0.0f32;
                for dy in 0..k {
                    let row = (y * k + dy) * width;
                    for dx in 0..k {
                        let i = 3 * (row + x * k + dx);
                        acc += 0.299 * rgb[i] as f32
                            + 0.587 * rgb[i + 1] as f32
                            + 0.114 * rgb[i + 2] as f32;
                    }
                }
                data[y * w + x] = (acc * norm + 0.5).min(255.0) as u8;
            }
        }
        Gray {
            width: w,
            height: h,
            data,
            scale: k,
            full: (width, height),
        }
    }

    /// Reads and converts a frame file (JPEG or PNG).
    pub fn load(path: &Path, max_width: usize) -> Result<Gray, GeomError> {
        let img = image::open(path).map_err(|e| GeomError::Image {
            path: path.to_path_buf(),
            msg: e.to_string(),
        })?;
        // An RGB frame (every JPEG here) is taken as it is, without a copy.
        let rgb = img.into_rgb8();
        let (w, h) = (rgb.width() as usize, rgb.height() as usize);
        Ok(Gray::from_rgb(rgb.as_raw(), w, h, max_width))
    }
}

/// The luma of each RGB pixel, rounded: the same f32 arithmetic as [`Gray::from_rgb`]'s general
/// path at factor 1, in a form the compiler vectorises (a third of a feature frame's time before).
fn luma(rgb: &[u8]) -> Vec<u8> {
    let mut out = vec![0u8; rgb.len() / 3];
    for (o, px) in out.iter_mut().zip(rgb.chunks_exact(3)) {
        let v = 0.299 * px[0] as f32 + 0.587 * px[1] as f32 + 0.114 * px[2] as f32;
        // `v` is never negative or NaN, so the integer clamp equals `.min(255.0) as u8`, and
        // unlike the float one it vectorises.
        *o = ((v + 0.5) as i32).min(255) as u8;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The general path's formula at factor 1, written out pixel by pixel.
    fn luma_reference(rgb: &[u8]) -> Vec<u8> {
        rgb.chunks_exact(3)
            .map(|p| {
                let mut acc = 0.0f32;
                acc += 0.299 * p[0] as f32 + 0.587 * p[1] as f32 + 0.114 * p[2] as f32;
                (acc * 1.0 + 0.5).min(255.0) as u8
            })
            .collect()
    }

    #[test]
    fn the_fast_luma_gives_the_general_formula_bit_for_bit() {
        // Every value of each channel against varied others, plus the extremes.
        let mut rgb = Vec::new();
        for v in 0..=255u8 {
            for (a, b) in [(0u8, 0u8), (255, 255), (v.wrapping_mul(7), v.wrapping_mul(13))] {
                rgb.extend_from_slice(&[v, a, b, a, v, b, a, b, v]);
            }
        }
        let mut state = 12345u32;
        for _ in 0..30_000 {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            rgb.push((state >> 24) as u8);
        }
        let n = rgb.len() / 3;
        assert_eq!(luma(&rgb[..3 * n]), luma_reference(&rgb[..3 * n]));
        let g = Gray::from_rgb(&rgb[..3 * n], n, 1, 0);
        assert_eq!(g.data, luma_reference(&rgb[..3 * n]));
        assert_eq!(g.data[0], 0);
        assert_eq!(luma(&[255, 255, 255]), vec![255]);
    }
}
