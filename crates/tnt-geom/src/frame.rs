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
        if w > 0 {
            // Row by row: the luma of each input row (f32, SIMD), summed into the output row in
            // the order (dy, dx) of the plain per-pixel loop, so the values are the same bit for
            // bit (tested against it).
            let norm = 1.0 / (k * k) as f32;
            let mut line = vec![0f32; w * k];
            let mut acc = vec![0f32; w];
            for (y, out) in data.chunks_exact_mut(w).enumerate() {
                acc.fill(0.0);
                for dy in 0..k {
                    let row = (y * k + dy) * width;
                    luma_f32(&rgb[3 * row..3 * (row + w * k)], &mut line);
                    accumulate(&mut acc, &line, k);
                }
                for (o, &a) in out.iter_mut().zip(&acc) {
                    let v = a * norm + 0.5;
                    debug_assert!((0.0..1024.0).contains(&v));
                    // SAFETY: `v` is a finite value in 0.5..=255.5 (a mean of lumas, plus
                    // 0.5), so it fits an i32; the integer clamp then equals the float
                    // `.min(255.0) as u8`, and unlike a saturating `as` the whole loop vectorises.
                    *o = unsafe { v.to_int_unchecked::<i32>() }.min(255) as u8;
                }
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
        let err = |msg: String| GeomError::Image {
            path: path.to_path_buf(),
            msg,
        };
        // Decoded by its bytes, not its name: a PNG saved as `.jpg` reads as what it is.
        let img = image::ImageReader::open(path)
            .and_then(|r| r.with_guessed_format())
            .map_err(|e| err(e.to_string()))?
            .decode()
            .map_err(|e| err(e.to_string()))?;
        // An RGB frame (every JPEG here) is taken as it is, without a copy.
        let rgb = img.into_rgb8();
        let (w, h) = (rgb.width() as usize, rgb.height() as usize);
        Ok(Gray::from_rgb(rgb.as_raw(), w, h, max_width))
    }
}

/// Adds each run of `k` values of `line` to its entry of `acc`, one value after the other in
/// row order (so the sums round as in the per-pixel loop); the common factors are unrolled at
/// compile time, which lets the compiler vectorise across `acc`.
fn accumulate(acc: &mut [f32], line: &[f32], k: usize) {
    // Inlined into each arm below, where `k` is a constant.
    #[inline(always)]
    fn runs(acc: &mut [f32], line: &[f32], k: usize) {
        for (a, px) in acc.iter_mut().zip(line.chunks_exact(k)) {
            for &l in px {
                *a += l;
            }
        }
    }
    match k {
        1 => runs(acc, line, 1),
        2 => runs(acc, line, 2),
        3 => runs(acc, line, 3),
        4 => runs(acc, line, 4),
        _ => runs(acc, line, k),
    }
}

/// The luma of one RGB pixel, in f32: what every grey value is made of.
#[inline(always)]
fn luma1(r: u8, g: u8, b: u8) -> f32 {
    0.299 * r as f32 + 0.587 * g as f32 + 0.114 * b as f32
}

/// The f32 luma of each pixel of `rgb` into `out` (one per pixel), with AVX2 where the CPU has it
/// (the same multiplications and additions in the same order, so the same values).
fn luma_f32(rgb: &[u8], out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked above).
        unsafe { luma_f32_avx2(rgb, out) };
        return;
    }
    luma_f32_scalar(rgb, out);
}

/// [`luma_f32`] one pixel at a time.
fn luma_f32_scalar(rgb: &[u8], out: &mut [f32]) {
    for (o, p) in out.iter_mut().zip(rgb.chunks_exact(3)) {
        *o = luma1(p[0], p[1], p[2]);
    }
}

/// The byte shuffles that gather each channel of 8 RGB pixels for [`luma_f32_avx2`], as (from
/// the load at byte 0, from the load at byte 8) for R, G and B: pixels 0-4 come from the first
/// (byte 3p + ch), pixels 5-7 from the second (byte 3p + ch - 8); -1 lanes become 0.
const SHUFFLES: [[i8; 16]; 6] = {
    let mut m = [[-1i8; 16]; 6];
    let mut ch = 0;
    while ch < 3 {
        let mut p = 0;
        while p < 8 {
            let byte = 3 * p as i8 + ch as i8;
            if p < 5 {
                m[2 * ch][p] = byte;
            } else {
                m[2 * ch + 1][p] = byte - 8;
            }
            p += 1;
        }
        ch += 1;
    }
    m
};

/// [`luma_f32`] eight pixels at a time: two overlapping 16-byte loads, each channel gathered by
/// byte shuffles, widened to f32, then `(0.299 r + 0.587 g) + 0.114 b` as in [`luma1`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn luma_f32_avx2(rgb: &[u8], out: &mut [f32]) {
    use std::arch::x86_64::*;
    let n = out.len().min(rgb.len() / 3);
    let load = |m: &[i8; 16]| {
        // SAFETY: the array holds 16 bytes.
        unsafe { _mm_loadu_si128(m.as_ptr().cast()) }
    };
    let [r_lo, r_hi, g_lo, g_hi, b_lo, b_hi] = SHUFFLES.each_ref().map(load);
    let (cr, cg, cb) = (
        _mm256_set1_ps(0.299),
        _mm256_set1_ps(0.587),
        _mm256_set1_ps(0.114),
    );
    let mut i = 0;
    // The load at byte 8 reads bytes 3i + 8 .. 3i + 24.
    while i + 8 <= n {
        // SAFETY: 3i + 24 <= 3n <= rgb.len(), and i + 8 <= n <= out.len().
        unsafe {
            let p = rgb.as_ptr().add(3 * i);
            let lo = _mm_loadu_si128(p as *const __m128i);
            let hi = _mm_loadu_si128(p.add(8) as *const __m128i);
            let chan = |ml, mh| {
                let bytes = _mm_or_si128(_mm_shuffle_epi8(lo, ml), _mm_shuffle_epi8(hi, mh));
                _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(bytes))
            };
            let (r, g, b) = (chan(r_lo, r_hi), chan(g_lo, g_hi), chan(b_lo, b_hi));
            let v = _mm256_add_ps(
                _mm256_add_ps(_mm256_mul_ps(cr, r), _mm256_mul_ps(cg, g)),
                _mm256_mul_ps(cb, b),
            );
            _mm256_storeu_ps(out.as_mut_ptr().add(i), v);
        }
        i += 8;
    }
    luma_f32_scalar(&rgb[3 * i..3 * n], &mut out[i..n]);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grey conversion as first written: every output pixel by itself, its k x k input
    /// pixels summed in row order.
    fn gray_reference(rgb: &[u8], width: usize, height: usize, k: usize) -> Vec<u8> {
        let (w, h) = (width / k, height / k);
        let norm = 1.0 / (k * k) as f32;
        let mut data = vec![0u8; w * h];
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
        data
    }

    fn noise(n: usize, seed: u32) -> Vec<u8> {
        let mut state = seed;
        (0..n)
            .map(|_| {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (state >> 24) as u8
            })
            .collect()
    }

    #[test]
    fn the_simd_luma_gives_the_per_pixel_formula_bit_for_bit() {
        // Every value of each channel against varied others, the extremes, and noise, at lengths
        // around the 8-pixel step.
        let mut rgb = Vec::new();
        for v in 0..=255u8 {
            for (a, b) in [
                (0u8, 0u8),
                (255, 255),
                (v.wrapping_mul(7), v.wrapping_mul(13)),
            ] {
                rgb.extend_from_slice(&[v, a, b, a, v, b, a, b, v]);
            }
        }
        rgb.extend(noise(30_000, 12345));
        let n = rgb.len() / 3;
        for len in [0, 1, 7, 8, 9, 15, 16, 17, n - 1, n] {
            let (mut fast, mut slow) = (vec![0f32; len], vec![0f32; len]);
            luma_f32(&rgb[..3 * len], &mut fast);
            luma_f32_scalar(&rgb[..3 * len], &mut slow);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&slow), "{len} pixels");
        }
        let g = Gray::from_rgb(&rgb[..3 * n], n, 1, 0);
        assert_eq!(g.data, gray_reference(&rgb[..3 * n], n, 1, 1));
        assert_eq!(g.data[0], 0);
        assert_eq!(Gray::from_rgb(&[255, 255, 255], 1, 1, 0).data, vec![255]);
    }

    #[test]
    fn downscaled_grey_frames_match_the_per_pixel_loop_bit_for_bit() {
        // Sizes not divisible by the factor or by 8, factors 1-5 (max_width picks them).
        for (width, height, max_width, k) in [
            (37, 5, 0, 1),
            (37, 5, 19, 2),
            (38, 6, 19, 2),
            (53, 7, 18, 3),
            (45, 8, 12, 4),
            (41, 9, 10, 5),
            (1920, 4, 960, 2),
            (2, 2, 1, 2),
            (1, 3, 1, 1),
        ] {
            let rgb = noise(3 * width * height, width as u32 * 7 + height as u32);
            let g = Gray::from_rgb(&rgb, width, height, max_width);
            assert_eq!(g.scale, k);
            assert_eq!((g.width, g.height), (width / k, height / k));
            assert_eq!(
                g.data,
                gray_reference(&rgb, width, height, k),
                "{width}x{height} / {k}"
            );
        }
        assert!(Gray::from_rgb(&[], 0, 0, 960).data.is_empty());
    }
}
