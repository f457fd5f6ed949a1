//! A 16-bit integer CPU forward pass of the re-ID network for x86-64 with AVX2, used on CPUs
//! without AVX-512 BF16: convolutions are GEMMs whose operands are quantised to i16 and
//! multiplied with `vpmaddwd` (two multiply-adds per 32-bit lane, i32 sums). The 3x3 stride-1
//! convolutions (88% of the multiply-adds) run as Winograd F(2x2, 3x3) ([`crate::wino`]), the
//! rest (the stem, the stride-2 and the 1x1 convolutions) as im2col GEMMs. Activations are
//! quantised per image and layer, so a crop's embedding does not depend on the other crops of its
//! batch; weights per output channel (and Winograd position). The scales are chosen so that no
//! i32 sum can overflow, whatever the input ([`SUM_LIMIT`]). Embeddings stay within cosine
//! 0.99999 of the fp32 network (checked by the tests). [`I16Net::new`] returns `None` on CPUs
//! without AVX2 and FMA.

use rayon::prelude::*;

use crate::fast::{
    avx2_fma, forward, maxpool_image, out_size, pooled_size, with_scratch, Act, Aligned, Layers,
};
use crate::fast32::store_row;
use crate::weights::{ConvSpec, ConvWeights, ReidWeights};
use crate::wino::Wino;

/// Output pixels per micro-kernel call.
pub(crate) const MR: usize = 6;
/// Output channels per micro-kernel call (two 8-lane registers of i32).
pub(crate) const NR: usize = 16;
/// The largest quantised activation magnitude: each image's largest activation maps to it.
pub(crate) const A_MAX: f32 = 4095.0;
/// The largest quantised weight magnitude.
pub(crate) const W_MAX: f32 = 16383.0;
/// The bound on every partial sum of one output: each channel's weight scale keeps `A_MAX` times
/// the sum of its quantised weights' magnitudes below it, so the i32 sums cannot overflow.
pub(crate) const SUM_LIMIT: f64 = 2_147_000_000.0;

/// Rounds `v` to the nearest i16, ties to even as the vector conversion does (the caller keeps
/// `v` within range), as u16 bits.
#[inline]
fn q16(v: f32) -> u16 {
    v.round_ties_even() as i16 as u16
}

/// The largest magnitude in `v` (0 for an empty slice; NaNs are ignored).
#[target_feature(enable = "avx2")]
unsafe fn max_abs(v: &[f32]) -> f32 {
    use std::arch::x86_64::*;
    let sign = _mm256_set1_ps(-0.0);
    let mut m = _mm256_setzero_ps();
    let mut chunks = v.chunks_exact(8);
    for c in &mut chunks {
        m = _mm256_max_ps(_mm256_andnot_ps(sign, _mm256_loadu_ps(c.as_ptr())), m);
    }
    let mut lanes = [0.0f32; 8];
    _mm256_storeu_ps(lanes.as_mut_ptr(), m);
    chunks
        .remainder()
        .iter()
        .chain(&lanes)
        .fold(0.0, |m, &x| if x.abs() > m { x.abs() } else { m })
}

/// Writes `v[i] * inv`, rounded to nearest (ties to even), to `q` as i16 bits; the caller keeps
/// `|v[i] * inv| <= A_MAX`.
#[target_feature(enable = "avx2")]
unsafe fn quantise(v: &[f32], inv: f32, q: &mut [u16]) {
    use std::arch::x86_64::*;
    let n = v.len().min(q.len());
    let s = _mm256_set1_ps(inv);
    let mut i = 0;
    while i + 16 <= n {
        let a = _mm256_cvtps_epi32(_mm256_mul_ps(_mm256_loadu_ps(v.as_ptr().add(i)), s));
        let b = _mm256_cvtps_epi32(_mm256_mul_ps(_mm256_loadu_ps(v.as_ptr().add(i + 8)), s));
        // packs works within 128-bit lanes, [a0-3 b0-3 a4-7 b4-7]: put the quarters in order.
        let p = _mm256_permute4x64_epi64(_mm256_packs_epi32(a, b), 0b11_01_10_00);
        _mm256_storeu_si256(q.as_mut_ptr().add(i) as *mut __m256i, p);
        i += 16;
    }
    for j in i..n {
        q[j] = q16(v[j] * inv);
    }
}

/// The finest dequantisation scale for one output channel's `n` weights `w`, against inputs of
/// magnitude at most `a_max`: no quantised weight exceeds `W_MAX`, and the worst-case sum (every
/// input at +-`a_max`, every weight rounded up) stays within `SUM_LIMIT`. 1 for a zero channel.
pub(crate) fn weight_scale(w: impl Iterator<Item = f64>, n: usize, a_max: f32) -> f32 {
    let room = SUM_LIMIT / a_max as f64 - 0.5 * n as f64;
    let (mut max, mut sum) = (0.0f64, 0.0f64);
    for v in w {
        max = max.max(v.abs());
        sum += v.abs();
    }
    let sc = (max / W_MAX as f64).max(sum / room);
    if sc > 0.0 {
        sc as f32
    } else {
        1.0
    }
}

/// A convolution packed for the kernel: weights as i16 pairs `[cout / NR][kpairs][NR]`, with one
/// dequantisation scale per output channel.
struct Packed {
    spec: ConvSpec,
    kpairs: usize,
    w: Aligned<u32>,
    scale: Vec<f32>,
    bias: Vec<f32>,
    /// The same convolution packed for Winograd F(2x2, 3x3), where it has that form.
    wino: Option<Wino>,
}

impl Packed {
    fn new(c: &ConvWeights) -> Packed {
        let s = c.spec;
        assert_eq!(s.cout % NR, 0, "output channels must be a multiple of {NR}");
        // An odd channel count is padded with a zero channel, as the activations are.
        let cp = s.cin.next_multiple_of(2);
        let k = s.k * s.k * cp;
        let kpairs = k / 2;
        // Flattened K order: (ky, kx, c), as im2col writes rows.
        let wk = |o: usize, kk: usize| -> f32 {
            let (tap, ci) = (kk / cp, kk % cp);
            let (ky, kx) = (tap / s.k, tap % s.k);
            if ci < s.cin {
                c.weight[((o * s.cin + ci) * s.k + ky) * s.k + kx]
            } else {
                0.0
            }
        };
        let scale: Vec<f32> = (0..s.cout)
            .map(|o| weight_scale((0..k).map(|kk| wk(o, kk) as f64), k, A_MAX))
            .collect();
        let q = |o: usize, kk: usize| -> u32 { q16(wk(o, kk) / scale[o]) as u32 };
        let tiles = s.cout / NR;
        let mut w = vec![0u32; tiles * kpairs * NR];
        for t in 0..tiles {
            for p in 0..kpairs {
                for j in 0..NR {
                    let o = t * NR + j;
                    w[(t * kpairs + p) * NR + j] = q(o, 2 * p) | q(o, 2 * p + 1) << 16;
                }
            }
        }
        Packed {
            spec: s,
            kpairs,
            w: Aligned::new(&w),
            scale,
            bias: c.bias.clone(),
            wino: Wino::new(c),
        }
    }
}

/// The kernel: `acc[r][..] = sum_p a[r][p] . w[p][..]` (i16 pairs, i32 sums) for MR rows (row
/// stride `lda` pairs) and NR channels, dequantised by the row scale `rs[r]` times the channel
/// scales `cs[..]`, written to `out` rows (stride `ldo`) with bias and, if not null, the residual
/// rows `res` (same stride) added, then ReLU if `relu`, for the first `rows` rows. `w` must be
/// 32-byte aligned (a tile of [`Aligned`] weights): its rows are read with aligned loads.
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn kernel(
    kpairs: usize,
    a: *const u32,
    lda: usize,
    w: *const u32,
    rs: *const f32,
    cs: *const f32,
    bias: *const f32,
    out: *mut f32,
    ldo: usize,
    rows: usize,
    res: *const f32,
    relu: bool,
) {
    use std::arch::x86_64::*;
    let mut acc = [[_mm256_setzero_si256(); 2]; MR];
    let mut rp = [a; MR];
    for (r, p) in rp.iter_mut().enumerate() {
        // Rows past `rows` re-read the last valid row; their results are not stored.
        *p = a.add(r.min(rows - 1) * lda);
    }
    for p in 0..kpairs {
        let w0 = _mm256_load_si256(w.add(p * NR) as *const __m256i);
        let w1 = _mm256_load_si256(w.add(p * NR + 8) as *const __m256i);
        for (accr, ap) in acc.iter_mut().zip(&rp) {
            let x = _mm256_set1_epi32(*ap.add(p) as i32);
            accr[0] = _mm256_add_epi32(accr[0], _mm256_madd_epi16(x, w0));
            accr[1] = _mm256_add_epi32(accr[1], _mm256_madd_epi16(x, w1));
        }
    }
    let c0 = _mm256_loadu_ps(cs);
    let c1 = _mm256_loadu_ps(cs.add(8));
    let b0 = _mm256_loadu_ps(bias);
    let b1 = _mm256_loadu_ps(bias.add(8));
    for (r, accr) in acc.iter().enumerate().take(rows) {
        let s = _mm256_set1_ps(*rs.add(r));
        let v0 = _mm256_fmadd_ps(_mm256_cvtepi32_ps(accr[0]), _mm256_mul_ps(s, c0), b0);
        let v1 = _mm256_fmadd_ps(_mm256_cvtepi32_ps(accr[1]), _mm256_mul_ps(s, c1), b1);
        let res_row = if res.is_null() { res } else { res.add(r * ldo) };
        store_row(out.add(r * ldo), v0, v1, res_row, relu);
    }
}

/// `x` (`n` images) quantised to i16: each image's scale (its largest magnitude maps to
/// `A_MAX`), and the values in u32 words of channel pairs (x86-64 is little-endian, so a pair's
/// first value is the word's low half, as the weights are packed). An odd channel count is padded
/// with a zero channel, as the weights are.
fn quantised(x: &Act, n: usize) -> (Vec<f32>, Vec<u32>) {
    let c = x.c;
    let plane = x.h * x.w * c;
    // SAFETY (all unsafe calls here): I16Net is only built when the CPU has avx2.
    let iscale: Vec<f32> = x
        .data
        .par_chunks(plane)
        .map(|img| {
            let max = unsafe { max_abs(img) };
            if max > 0.0 {
                max / A_MAX
            } else {
                1.0
            }
        })
        .collect();
    let h = c.div_ceil(2);
    let mut xp = vec![0u32; n * x.h * x.w * h];
    if c.is_multiple_of(2) {
        // SAFETY: the u16 view lies within the words' bytes (u16 aligns within u32), and `xp`
        // is not touched otherwise while the view lives.
        let q =
            unsafe { std::slice::from_raw_parts_mut(xp.as_mut_ptr().cast::<u16>(), 2 * xp.len()) };
        q.par_chunks_mut(plane)
            .zip(x.data.par_chunks(plane))
            .zip(&iscale)
            .for_each(|((q, v), &sc)| unsafe { quantise(v, 1.0 / sc, q) });
    } else {
        xp.par_chunks_mut(x.h * x.w * h)
            .zip(x.data.par_chunks(plane))
            .zip(&iscale)
            .for_each(|((q, v), &sc)| {
                let inv = 1.0 / sc;
                for (qp, vp) in q.chunks_exact_mut(h).zip(v.chunks_exact(c)) {
                    for (j, &val) in vp.iter().enumerate() {
                        qp[j / 2] |= (q16(val * inv) as u32) << (16 * (j % 2));
                    }
                }
            });
    }
    (iscale, xp)
}

/// Convolution (+bias, + `res` if given, then ReLU if `relu`) of `x` (channel-last f32, `n`
/// images) by `pc`; output channel-last f32.
fn conv(x: &Act, n: usize, pc: &Packed, res: Option<&Act>, relu: bool) -> Act {
    let s = pc.spec;
    let (ho, wo) = out_size(x, s);
    let (m, cout) = (n * ho * wo, s.cout);
    let (iscale, xp) = quantised(x, n);
    if let Some(wp) = pc.wino.as_ref().filter(|wp| wp.fits(x)) {
        // SAFETY: a shared u16 view of the words' bytes (the channels are even here).
        let xq = unsafe { std::slice::from_raw_parts(xp.as_ptr().cast::<u16>(), 2 * xp.len()) };
        return crate::wino::conv(x, n, wp, xq, &iscale, res, relu);
    }
    let mut out = vec![0.0f32; m * cout];
    let chunk_rows = chunk_rows(pc.kpairs);
    out.par_chunks_mut(chunk_rows * cout)
        .enumerate()
        .for_each(|(ci, out_chunk)| {
            let m0 = ci * chunk_rows;
            let rows = (m - m0).min(chunk_rows);
            direct_rows(x, pc, &xp, &iscale, m0, rows, out_chunk, res, relu);
        });
    Act {
        h: ho,
        w: wo,
        c: cout,
        data: out,
    }
}

/// The stem (convolution, bias, ReLU) and the 3x3 stride-2 max pool after it, one image at a
/// time, so that the full-resolution stem output (2 MB per crop) never leaves the cache; the same
/// values as [`conv`] then [`maxpool3s2`](crate::fast::maxpool3s2).
fn stem_pool(x: &Act, n: usize, pc: &Packed) -> Act {
    let s = pc.spec;
    let (ho, wo) = out_size(x, s);
    let (ph, pw) = pooled_size(ho, wo);
    let cout = s.cout;
    let (iscale, xp) = quantised(x, n);
    let chunk_rows = chunk_rows(pc.kpairs);
    let mut out = vec![0.0f32; n * ph * pw * cout];
    out.par_chunks_mut(ph * pw * cout)
        .enumerate()
        .for_each(|(img, pooled)| {
            // The stem's output is written whole (every row by direct_rows) before the pool reads it.
            with_scratch(ho * wo * cout, |full: &mut [f32]| {
                for (ci, part) in full.chunks_mut(chunk_rows * cout).enumerate() {
                    let m0 = img * ho * wo + ci * chunk_rows;
                    direct_rows(x, pc, &xp, &iscale, m0, part.len() / cout, part, None, true);
                }
                maxpool_image(full, ho, wo, cout, pooled);
            })
        });
    Act {
        h: ph,
        w: pw,
        c: cout,
        data: out,
    }
}

/// Rows of the direct path per parallel chunk: about 256 KB of im2col rows, a multiple of MR.
fn chunk_rows(kpairs: usize) -> usize {
    ((256 * 1024) / (kpairs * MR * 4)).clamp(1, 64) * MR
}

/// The direct path's output rows `m0..m0 + rows` (image-major output pixels) of the convolution
/// of `x` by `pc`, given `x` quantised (`xp`, u32 words of channel pairs, see [`conv`]) and each
/// image's scale, written to `out` (`rows x cout`) with bias, `res` (the whole residual, if
/// given) and ReLU if `relu`.
#[allow(clippy::too_many_arguments)]
fn direct_rows(
    x: &Act,
    pc: &Packed,
    xp: &[u32],
    iscale: &[f32],
    m0: usize,
    rows: usize,
    out: &mut [f32],
    res: Option<&Act>,
    relu: bool,
) {
    let s = pc.spec;
    let (ho, wo) = out_size(x, s);
    let (cout, kpairs, h) = (s.cout, pc.kpairs, x.c.div_ceil(2));
    let (k, pad) = (s.k, s.pad() as isize);
    // im2col, row-major [row][kpair] of i16 pairs; out-of-image taps stay zero. For each kernel
    // row, the taps inside the image are consecutive input pixels, so one copy.
    let mut a = vec![0u32; rows * kpairs];
    for r in 0..rows {
        let arow = &mut a[r * kpairs..(r + 1) * kpairs];
        let mi = m0 + r;
        let (img, rem) = (mi / (ho * wo), mi % (ho * wo));
        let (oy, ox) = (rem / wo, rem % wo);
        let ix0 = (ox * s.stride) as isize - pad;
        let kx0 = (-ix0).max(0) as usize;
        let kx1 = (x.w as isize - ix0).clamp(0, k as isize) as usize;
        if kx0 >= kx1 {
            continue;
        }
        for ky in 0..k {
            let iy = (oy * s.stride + ky) as isize - pad;
            if iy < 0 || iy >= x.h as isize {
                continue;
            }
            let px = (img * x.h + iy as usize) * x.w + (ix0 + kx0 as isize) as usize;
            let len = (kx1 - kx0) * h;
            arow[(ky * k + kx0) * h..][..len].copy_from_slice(&xp[px * h..][..len]);
        }
    }
    // Each row's activation scale: its image's.
    let rs: Vec<f32> = (0..rows).map(|r| iscale[(m0 + r) / (ho * wo)]).collect();
    for t in 0..cout / NR {
        let wt = &pc.w[t * kpairs * NR..(t + 1) * kpairs * NR];
        for r0 in (0..rows).step_by(MR) {
            // SAFETY: I16Net is only built when the CPU has avx2 and fma. The kernel reads rows
            // r0..r0+MR (clamped to `rows`) of `a`, one weight tile, the row scales of the rows
            // it stores and NR channel scales and biases, and writes min(MR, rows - r0) rows of
            // `out`.
            unsafe {
                kernel(
                    kpairs,
                    a.as_ptr().add(r0 * kpairs),
                    kpairs,
                    wt.as_ptr(),
                    rs.as_ptr().add(r0),
                    pc.scale.as_ptr().add(t * NR),
                    pc.bias.as_ptr().add(t * NR),
                    out.as_mut_ptr().add(r0 * cout + t * NR),
                    cout,
                    (rows - r0).min(MR),
                    res.map_or(std::ptr::null(), |x| {
                        x.data.as_ptr().add((m0 + r0) * cout + t * NR)
                    }),
                    relu,
                );
            }
        }
    }
}

/// The re-ID network in 16-bit integers on AVX2 (see the module docs).
pub struct I16Net(Layers<Packed>);

impl I16Net {
    /// Packs and quantises the weights; `None` when this CPU lacks AVX2 or FMA.
    pub fn new(w: &ReidWeights) -> Option<I16Net> {
        avx2_fma().then(|| I16Net(Layers::new(w, Packed::new)))
    }

    /// Embeds `n` normalised crops (`n x 3 x 128 x 64`, channel-major): `n x 512` L2-normalised.
    pub fn embed(&self, crops: &[f32], n: usize) -> Vec<f32> {
        forward(&self.0, crops, n, stem_pool, conv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conv_ref::{assert_matches_reference, case, lcg, random_conv};
    use crate::fast::maxpool3s2;

    #[test]
    fn no_channel_can_overflow_its_i32_sums() {
        let mut seed = 7;
        // The network's largest K (3 x 3 x 512) and a 1 x 1 one; channels of small, wide and
        // heavy-tailed weights (one large outlier), and an all-zero channel.
        for (cin, k) in [(512, 3), (64, 1), (3, 3)] {
            let spec = ConvSpec {
                cin,
                cout: 32,
                k,
                stride: 1,
            };
            let kk = cin * k * k;
            let weight: Vec<f32> = (0..32 * kk)
                .map(|i| {
                    let (o, j) = (i / kk, i % kk);
                    match o % 4 {
                        0 => 1e-3 * lcg(&mut seed),
                        1 => 5.0 * lcg(&mut seed),
                        2 if j == 0 => 40.0,
                        2 => 0.01 * lcg(&mut seed),
                        _ if o == 31 => 0.0,
                        _ => lcg(&mut seed).powi(5),
                    }
                })
                .collect();
            let c = ConvWeights {
                spec,
                weight,
                bias: vec![0.0; 32],
            };
            let p = Packed::new(&c);
            for o in 0..32 {
                let (mut sum, mut max) = (0i64, 0i64);
                for t in 0..p.kpairs {
                    let v = p.w[((o / NR) * p.kpairs + t) * NR + o % NR];
                    for h in [v as u16 as i16, (v >> 16) as u16 as i16] {
                        sum += (h as i64).abs();
                        max = max.max((h as i64).abs());
                    }
                }
                assert!(max <= W_MAX as i64, "cin {cin} channel {o}: weight {max}");
                assert!(
                    A_MAX as i64 * sum <= i32::MAX as i64,
                    "cin {cin} channel {o}: worst sum {}",
                    A_MAX as i64 * sum
                );
                // The quantised weights still resolve the channel: its largest weight takes at
                // least 200 steps (the worst case, evenly spread weights at the largest K, gets
                // about 2 x 2^31 / A_MAX / K = 227), unless the channel is all zero.
                if o != 31 {
                    assert!(
                        max >= 200,
                        "cin {cin} channel {o}: largest weight {max} steps"
                    );
                }
            }
        }
    }

    #[test]
    fn quantise_rounds_like_the_scalar_rule_and_max_abs_finds_the_largest() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut seed = 3;
        let v: Vec<f32> = (0..37).map(|_| 3.0 * lcg(&mut seed)).collect();
        let mut q = vec![0u16; v.len()];
        // SAFETY: checked above that the CPU has avx2.
        let m = unsafe { max_abs(&v) };
        assert_eq!(m, v.iter().fold(0.0f32, |a, x| a.max(x.abs())));
        let inv = A_MAX / m;
        unsafe { quantise(&v, inv, &mut q) };
        for (x, q) in v.iter().zip(&q) {
            assert_eq!(*q, q16(x * inv), "{x}");
        }
        assert!(q.iter().any(|&q| (q as i16).unsigned_abs() == A_MAX as u16));
        assert_eq!(unsafe { max_abs(&[]) }, 0.0);
        assert_eq!(unsafe { max_abs(&[f32::NAN, -2.0]) }, 2.0);
    }

    #[test]
    fn winograd_and_direct_convolutions_match_an_f64_reference() {
        if !avx2_fma() {
            return;
        }
        let mut seed = 11;
        // Heights and widths whose tile counts do not fill the 6-row kernel, and one (64 x 32)
        // whose tiles span several chunks; odd channels (the padded stem), a stride-2 and a 1x1
        // convolution take the direct path.
        for (h, w, cin, cout, k, stride, wino) in [
            (6, 4, 16, 16, 3, 1, true),
            (10, 6, 32, 48, 3, 1, true),
            (2, 2, 64, 16, 3, 1, true),
            (64, 32, 64, 16, 3, 1, true),
            (7, 5, 16, 16, 3, 1, false),
            (8, 6, 3, 16, 3, 1, false),
            (8, 6, 32, 32, 3, 2, false),
            (8, 6, 32, 16, 1, 2, false),
        ] {
            let spec = ConvSpec {
                cin,
                cout,
                k,
                stride,
            };
            let (c, x, res) = case(h, w, spec, &mut seed);
            let p = Packed::new(&c);
            assert_eq!(
                p.wino.as_ref().is_some_and(|wp| wp.fits(&x)),
                wino,
                "{spec:?}"
            );
            let mut direct = Packed::new(&c);
            direct.wino = None;
            for net in [&p, &direct] {
                let what = format!("{spec:?} {h}x{w} wino {}", net.wino.is_some());
                assert_matches_reference(&c, &x, &res, 2e-3, &what, |x, n, res, relu| {
                    conv(x, n, net, res, relu)
                });
            }
        }
    }

    #[test]
    fn the_fused_stem_and_pool_give_the_unfused_values_bit_for_bit() {
        if !avx2_fma() {
            return;
        }
        let mut seed = 13;
        // Odd sizes: the pool's last row and column and the chunks of rows do not divide evenly.
        for (h, w) in [(128, 64), (13, 7)] {
            let spec = ConvSpec {
                cin: 3,
                cout: 32,
                k: 3,
                stride: 1,
            };
            let p = Packed::new(&random_conv(spec, &mut seed));
            let n = 3;
            let x = Act {
                h,
                w,
                c: 3,
                data: (0..n * h * w * 3).map(|_| 2.0 * lcg(&mut seed)).collect(),
            };
            let fused = stem_pool(&x, n, &p);
            let apart = maxpool3s2(&conv(&x, n, &p, None, true), n);
            assert_eq!((fused.h, fused.w, fused.c), (apart.h, apart.w, apart.c));
            assert!(fused
                .data
                .iter()
                .zip(&apart.data)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
        }
    }

    #[test]
    fn no_winograd_position_can_overflow_its_i32_sums() {
        let mut seed = 5;
        for cin in [512, 16, 256] {
            let spec = ConvSpec {
                cin,
                cout: 32,
                k: 3,
                stride: 1,
            };
            let mut c = random_conv(spec, &mut seed);
            // One channel of equal weights (the worst sum for its size), one all zero.
            let kk = cin * 9;
            c.weight[..kk].iter_mut().for_each(|v| *v = 0.05);
            c.weight[kk..2 * kk].iter_mut().for_each(|v| *v = 0.0);
            let p = Packed::new(&c);
            let wp = p
                .wino
                .as_ref()
                .expect("a 3x3 stride-1 conv packs for Winograd");
            let cpairs = cin / 2;
            let tiles = 32 / NR;
            for xi in 0..16 {
                for o in 0..32 {
                    let (mut sum, mut max) = (0i64, 0i64);
                    for q in 0..cpairs {
                        let v = wp.w[((xi * tiles + o / NR) * cpairs + q) * NR + o % NR];
                        for h in [v as u16 as i16, (v >> 16) as u16 as i16] {
                            sum += (h as i64).abs();
                            max = max.max((h as i64).abs());
                        }
                    }
                    assert!(
                        max <= W_MAX as i64,
                        "cin {cin} position {xi} channel {o}: {max}"
                    );
                    assert!(
                        4 * A_MAX as i64 * sum <= i32::MAX as i64,
                        "cin {cin} position {xi} channel {o}: worst sum {}",
                        4 * A_MAX as i64 * sum
                    );
                }
            }
        }
    }
}
