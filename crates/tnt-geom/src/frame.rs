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
        let rgb = img.to_rgb8();
        let (w, h) = (rgb.width() as usize, rgb.height() as usize);
        Ok(Gray::from_rgb(rgb.as_raw(), w, h, max_width))
    }
}
