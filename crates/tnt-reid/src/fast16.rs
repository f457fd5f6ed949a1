//! A 16-bit integer CPU forward pass of the re-ID network for x86-64 with AVX2, used on CPUs
//! without AVX-512 BF16: every convolution is an im2col GEMM whose operands are quantised to i16
//! and multiplied with `vpmaddwd` (two multiply-adds per 32-bit lane, i32 sums). Activations are
//! quantised per image and layer, so a crop's embedding does not depend on the other crops of its
//! batch; weights per output channel. The scales are chosen so that no i32 sum can overflow,
//! whatever the input ([`SUM_LIMIT`]). Embeddings stay within cosine 0.99999 of the fp32 network
//! (checked by the tests). [`I16Net::new`] returns `None` on CPUs without AVX2 and FMA.

use rayon::prelude::*;

use crate::fast::{forward, out_size, taps, Act};
use crate::fast32::store_row;
use crate::weights::{Block, ConvSpec, ConvWeights, ReidWeights};

/// Output pixels per micro-kernel call.
const MR: usize = 6;
/// Output channels per micro-kernel call (two 8-lane registers of i32).
const NR: usize = 16;
/// The largest quantised activation magnitude: each image's largest activation maps to it.
const A_MAX: f32 = 4095.0;
/// The largest quantised weight magnitude.
const W_MAX: f32 = 16383.0;
/// The bound on every partial sum of one output: each channel's weight scale keeps `A_MAX` times
/// the sum of its quantised weights' magnitudes below it, so the i32 sums cannot overflow.
const SUM_LIMIT: f64 = 2_147_000_000.0;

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

/// A convolution packed for the kernel: weights as i16 pairs `[cout / NR][kpairs][NR]`, with one
/// dequantisation scale per output channel.
struct Packed {
    spec: ConvSpec,
    kpairs: usize,
    w: Vec<u32>,
    scale: Vec<f32>,
    bias: Vec<f32>,
}

impl Packed {
    fn new(c: &ConvWeights) -> Packed {
        let s = c.spec;
        assert_eq!(s.cout % NR, 0, "output channels must be a multiple of {NR}");
        let k = s.k * s.k * s.cin;
        let kpairs = k.div_ceil(2);
        // Flattened K order: (ky, kx, c), as im2col writes rows.
        let wk = |o: usize, kk: usize| -> f32 {
            let (tap, ci) = (kk / s.cin, kk % s.cin);
            let (ky, kx) = (tap / s.k, tap % s.k);
            c.weight[((o * s.cin + ci) * s.k + ky) * s.k + kx]
        };
        // Per channel, the finest scale that keeps every weight within W_MAX and the worst-case
        // sum (every activation at +-A_MAX, each weight rounded up) within SUM_LIMIT.
        let room = SUM_LIMIT / A_MAX as f64 - 0.5 * k as f64;
        let scale: Vec<f32> = (0..s.cout)
            .map(|o| {
                let (mut max, mut sum) = (0.0f64, 0.0f64);
                for kk in 0..k {
                    let v = (wk(o, kk) as f64).abs();
                    max = max.max(v);
                    sum += v;
                }
                let sc = (max / W_MAX as f64).max(sum / room);
                if sc > 0.0 {
                    sc as f32
                } else {
                    1.0
                }
            })
            .collect();
        let q = |o: usize, kk: usize| -> u32 {
            if kk >= k {
                return 0;
            }
            q16(wk(o, kk) / scale[o]) as u32
        };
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
            w,
            scale,
            bias: c.bias.clone(),
        }
    }
}

/// The kernel: `acc[r][..] = sum_p a[r][p] . w[p][..]` (i16 pairs, i32 sums) for MR rows (row
/// stride `lda` pairs) and NR channels, dequantised by the row scale `rs[r]` times the channel
/// scales `cs[..]`, written to `out` rows (stride `ldo`) with bias and, if not null, the residual
/// rows `res` (same stride) added, then ReLU if `relu`, for the first `rows` rows.
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn kernel(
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
        let w0 = _mm256_loadu_si256(w.add(p * NR) as *const __m256i);
        let w1 = _mm256_loadu_si256(w.add(p * NR + 8) as *const __m256i);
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

/// Convolution (+bias, + `res` if given, then ReLU if `relu`) of `x` (channel-last f32, `n`
/// images) by `pc`; output channel-last f32.
fn conv(x: &Act, n: usize, pc: &Packed, res: Option<&Act>, relu: bool) -> Act {
    let s = pc.spec;
    let (ho, wo) = out_size(x, s);
    let m = n * ho * wo;
    let (cout, kpairs, c) = (s.cout, pc.kpairs, x.c);
    let plane = x.h * x.w * c;
    // SAFETY (both unsafe calls below): I16Net is only built when the CPU has avx2.
    // Each image's scale: its largest magnitude maps to A_MAX.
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
    // The quantised input, one i16 per value, written once into u32 words: read as channel pairs
    // when the channels are even, else as single u16 values (x86-64 is little-endian, so the
    // pair's first value is the word's low half, as the weights are packed).
    let len = x.data.len();
    let mut xp = vec![0u32; len.div_ceil(2)];
    {
        // SAFETY: the u16 view lies within the words' bytes (u16 aligns within u32), and `xp`
        // is not touched otherwise while the view lives.
        let q = unsafe { std::slice::from_raw_parts_mut(xp.as_mut_ptr().cast::<u16>(), len) };
        q.par_chunks_mut(plane)
            .zip(x.data.par_chunks(plane))
            .zip(&iscale)
            .for_each(|((q, v), &sc)| unsafe { quantise(v, 1.0 / sc, q) });
    }
    // SAFETY: as above, a shared view beside the shared reads of `xp` below.
    let xq: &[u16] = unsafe { std::slice::from_raw_parts(xp.as_ptr().cast::<u16>(), len) };
    let even = c.is_multiple_of(2);
    let mut out = vec![0.0f32; m * cout];
    // Rows per parallel chunk: about 256 KB of A, a multiple of MR.
    let chunk_rows = ((256 * 1024) / (kpairs * MR * 4)).clamp(1, 64) * MR;
    out.par_chunks_mut(chunk_rows * cout)
        .enumerate()
        .for_each(|(ci, out_chunk)| {
            let m0 = ci * chunk_rows;
            let rows = (m - m0).min(chunk_rows);
            // im2col, row-major [row][kpair] of i16 pairs; out-of-image taps stay zero.
            let mut a = vec![0u32; rows * kpairs];
            let mut tmp = if even {
                Vec::new()
            } else {
                vec![0u16; 2 * kpairs]
            };
            for r in 0..rows {
                let arow = &mut a[r * kpairs..(r + 1) * kpairs];
                if even {
                    let h = c / 2;
                    taps(x, s, (ho, wo), m0 + r, |tap, px| {
                        arow[tap * h..(tap + 1) * h].copy_from_slice(&xp[px * h..(px + 1) * h]);
                    });
                } else {
                    tmp.iter_mut().for_each(|v| *v = 0);
                    taps(x, s, (ho, wo), m0 + r, |tap, px| {
                        tmp[tap * c..(tap + 1) * c].copy_from_slice(&xq[px * c..(px + 1) * c]);
                    });
                    for (p, v) in arow.iter_mut().enumerate() {
                        *v = tmp[2 * p] as u32 | (tmp[2 * p + 1] as u32) << 16;
                    }
                }
            }
            // Each row's activation scale: its image's.
            let rs: Vec<f32> = (0..rows).map(|r| iscale[(m0 + r) / (ho * wo)]).collect();
            for t in 0..cout / NR {
                let wt = &pc.w[t * kpairs * NR..(t + 1) * kpairs * NR];
                for r0 in (0..rows).step_by(MR) {
                    // SAFETY: I16Net is only built when the CPU has avx2 and fma. The kernel
                    // reads rows r0..r0+MR (clamped to `rows`) of `a`, one weight tile, the row
                    // scales of the rows it stores and NR channel scales and biases, and writes
                    // min(MR, rows - r0) rows of the chunk's output.
                    unsafe {
                        kernel(
                            kpairs,
                            a.as_ptr().add(r0 * kpairs),
                            kpairs,
                            wt.as_ptr(),
                            rs.as_ptr().add(r0),
                            pc.scale.as_ptr().add(t * NR),
                            pc.bias.as_ptr().add(t * NR),
                            out_chunk.as_mut_ptr().add(r0 * cout + t * NR),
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
        });
    Act {
        h: ho,
        w: wo,
        c: cout,
        data: out,
    }
}

/// The re-ID network in 16-bit integers on AVX2 (see the module docs).
pub struct I16Net {
    stem: Packed,
    blocks: Vec<Block<Packed>>,
}

impl I16Net {
    /// Packs and quantises the weights; `None` when this CPU lacks AVX2 or FMA.
    pub fn new(w: &ReidWeights) -> Option<I16Net> {
        if !(std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma"))
        {
            return None;
        }
        let (stem, blocks) = w.layers(Packed::new);
        Some(I16Net { stem, blocks })
    }

    /// Embeds `n` normalised crops (`n x 3 x 128 x 64`, channel-major): `n x 512` L2-normalised.
    pub fn embed(&self, crops: &[f32], n: usize) -> Vec<f32> {
        forward(&self.stem, &self.blocks, crops, n, conv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tiny deterministic generator of values in [-1, 1).
    fn lcg(seed: &mut u64) -> f32 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    }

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
}
