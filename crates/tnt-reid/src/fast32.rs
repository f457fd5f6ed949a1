//! A fast fp32 CPU forward pass of the re-ID network for x86-64 with AVX2 and FMA, used on CPUs
//! without AVX-512 BF16 when `TNT_REID_BACKEND=fp32` asks for it (else [`crate::fast16`]'s i16
//! network runs there): the 3x3 stride-1 convolutions run as Winograd F(4x4, 3x3)
//! ([`crate::wino43`]), the rest (the stem, the stride-2 and the 1x1 convolutions) as im2col
//! GEMMs, all multiplied in fp32 with `vfmadd231ps` by a 6 x 16 micro-kernel (12 accumulator
//! registers), activations channel-last, as in [`crate::fast`]. Embeddings agree with the fp32
//! burn network to rounding (checked by the tests). [`Fp32Net::new`] returns `None` on CPUs
//! without the instructions.

use rayon::prelude::*;

use crate::fast::{avx2_fma, chunk_gemm, forward_pooled, out_size, taps, Act, Aligned, Layers};
use crate::weights::{ConvSpec, ConvWeights, ReidWeights};
use crate::wino43::Wino43;

/// Output pixels per micro-kernel call.
pub(crate) const MR: usize = 6;
/// Output channels per micro-kernel call (two 8-lane registers).
pub(crate) const NR: usize = 16;

/// A convolution packed for the kernel: weights `[cout / NR][k][NR]`, k = (ky, kx, c) as im2col
/// writes rows.
struct Packed {
    spec: ConvSpec,
    k: usize,
    w: Aligned<f32>,
    bias: Vec<f32>,
    /// The same convolution packed for Winograd F(4x4, 3x3), where it has that form.
    wino: Option<Wino43>,
}

impl Packed {
    fn new(c: &ConvWeights) -> Packed {
        let s = c.spec;
        assert_eq!(s.cout % NR, 0, "output channels must be a multiple of {NR}");
        let k = s.k * s.k * s.cin;
        let tiles = s.cout / NR;
        let mut w = vec![0.0f32; tiles * k * NR];
        for t in 0..tiles {
            for kk in 0..k {
                let (tap, ci) = (kk / s.cin, kk % s.cin);
                let (ky, kx) = (tap / s.k, tap % s.k);
                for j in 0..NR {
                    let o = t * NR + j;
                    w[(t * k + kk) * NR + j] = c.weight[((o * s.cin + ci) * s.k + ky) * s.k + kx];
                }
            }
        }
        Packed {
            spec: s,
            k,
            w: Aligned::new(&w),
            bias: c.bias.clone(),
            wino: Wino43::new(c),
        }
    }
}

/// The kernel: `acc[r][..] = sum_p a[r][p] * w[p][..]` for MR rows (row stride `lda`) and NR
/// channels, written to `out` rows (stride `ldo`) with bias and, if not null, the residual rows
/// `res` (same stride) added, then ReLU if `relu`, for the first `rows` rows. `w` must be 32-byte
/// aligned (a tile of [`Aligned`] weights): its rows are read with aligned loads.
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn kernel(
    k: usize,
    a: *const f32,
    lda: usize,
    w: *const f32,
    bias: *const f32,
    out: *mut f32,
    ldo: usize,
    rows: usize,
    res: *const f32,
    relu: bool,
) {
    use std::arch::x86_64::*;
    let mut acc = [[_mm256_setzero_ps(); 2]; MR];
    let mut rp = [a; MR];
    for (r, p) in rp.iter_mut().enumerate() {
        // Rows past `rows` re-read the last valid row; their results are not stored.
        *p = a.add(r.min(rows - 1) * lda);
    }
    for p in 0..k {
        let w0 = _mm256_load_ps(w.add(p * NR));
        let w1 = _mm256_load_ps(w.add(p * NR + 8));
        for (accr, ap) in acc.iter_mut().zip(&rp) {
            let x = _mm256_broadcast_ss(&*ap.add(p));
            accr[0] = _mm256_fmadd_ps(x, w0, accr[0]);
            accr[1] = _mm256_fmadd_ps(x, w1, accr[1]);
        }
    }
    let b0 = _mm256_loadu_ps(bias);
    let b1 = _mm256_loadu_ps(bias.add(8));
    for (r, accr) in acc.iter().enumerate().take(rows) {
        let v0 = _mm256_add_ps(accr[0], b0);
        let v1 = _mm256_add_ps(accr[1], b1);
        let res_row = if res.is_null() { res } else { res.add(r * ldo) };
        store_row(out.add(r * ldo), v0, v1, res_row, relu);
    }
}

/// Stores one output row of 16 channels, `v0` and `v1`, at `o`, after adding the residual row
/// `res` (if not null) and applying ReLU (if `relu`): the epilogue of the AVX2 kernels.
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) unsafe fn store_row(
    o: *mut f32,
    mut v0: std::arch::x86_64::__m256,
    mut v1: std::arch::x86_64::__m256,
    res: *const f32,
    relu: bool,
) {
    use std::arch::x86_64::*;
    if !res.is_null() {
        v0 = _mm256_add_ps(v0, _mm256_loadu_ps(res));
        v1 = _mm256_add_ps(v1, _mm256_loadu_ps(res.add(8)));
    }
    if relu {
        let zero = _mm256_setzero_ps();
        v0 = _mm256_max_ps(v0, zero);
        v1 = _mm256_max_ps(v1, zero);
    }
    _mm256_storeu_ps(o, v0);
    _mm256_storeu_ps(o.add(8), v1);
}

/// Convolution (+bias, + `res` if given, then ReLU if `relu`) of `x` (channel-last f32) by `pc`;
/// output channel-last f32.
fn conv(x: &Act, n: usize, pc: &Packed, res: Option<&Act>, relu: bool) -> Act {
    let s = pc.spec;
    let (ho, wo) = out_size(x, s);
    let m = n * ho * wo;
    if let Some(wp) = pc.wino.as_ref().filter(|wp| wp.fits(x)) {
        return crate::wino43::conv(x, n, wp, res, relu);
    }
    let (cout, k, c) = (s.cout, pc.k, x.c);
    let mut out = vec![0.0f32; m * cout];
    // Rows per parallel chunk: about 256 KB of A, a multiple of MR.
    let chunk_rows = ((256 * 1024) / (k * MR * 4)).clamp(1, 128) * MR;
    out.par_chunks_mut(chunk_rows * cout)
        .enumerate()
        .for_each(|(ci, out_chunk)| {
            let m0 = ci * chunk_rows;
            let rows = (m - m0).min(chunk_rows);
            // im2col, row-major [row][k]; out-of-image taps stay zero.
            let mut a = vec![0.0f32; rows * k];
            for (r, arow) in a.chunks_exact_mut(k).enumerate() {
                taps(x, s, (ho, wo), m0 + r, |tap, px| {
                    arow[tap * c..(tap + 1) * c].copy_from_slice(&x.data[px * c..(px + 1) * c]);
                });
            }
            // SAFETY: Fp32Net is only built when the CPU has avx2 and fma; `a` holds `rows` rows
            // of `k` values and `pc.w` whole tiles of `k * NR`.
            unsafe {
                chunk_gemm(
                    kernel,
                    (MR, NR),
                    k,
                    &a,
                    rows,
                    &pc.w,
                    &pc.bias,
                    out_chunk,
                    cout,
                    res,
                    m0,
                    relu,
                )
            };
        });
    Act {
        h: ho,
        w: wo,
        c: cout,
        data: out,
    }
}

/// The re-ID network in fp32 on AVX2 + FMA (see the module docs).
pub struct Fp32Net(Layers<Packed>);

impl Fp32Net {
    /// Packs the weights; `None` when this CPU lacks AVX2 or FMA.
    pub fn new(w: &ReidWeights) -> Option<Fp32Net> {
        avx2_fma().then(|| Fp32Net(Layers::new(w, Packed::new)))
    }

    /// Embeds `n` normalised crops (`n x 3 x 128 x 64`, channel-major): `n x 512` L2-normalised.
    pub fn embed(&self, crops: &[f32], n: usize) -> Vec<f32> {
        forward_pooled(&self.0, crops, n, conv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conv_ref::{assert_matches_reference, case};

    #[test]
    fn winograd_and_direct_convolutions_match_an_f64_reference() {
        if !avx2_fma() {
            return;
        }
        let mut seed = 17;
        // Tile counts that do not fill the 6-row kernel or a chunk (20 x 12 at 16 channels: 15
        // tiles per image), a chunk boundary inside an image (64 x 32 at 512 channels: 128 tiles
        // per image, 48 per chunk), 4 x 4 (one tile), and sizes that take the direct path: a
        // height that is not a multiple of 4, input channels that are not a multiple of 8, a
        // stride-2 and a 1x1 convolution.
        for (h, w, cin, cout, k, stride, wino) in [
            (4, 4, 8, 16, 3, 1, true),
            (20, 12, 16, 32, 3, 1, true),
            (64, 32, 512, 16, 3, 1, true),
            (8, 8, 64, 48, 3, 1, true),
            (6, 8, 16, 16, 3, 1, false),
            (8, 8, 3, 16, 3, 1, false),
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
                "{spec:?} {h}x{w}"
            );
            let mut direct = Packed::new(&c);
            direct.wino = None;
            for net in [&p, &direct] {
                // fp32 rounding, which F(4x4, 3x3)'s transforms (factors up to 8 and 1/24)
                // amplify.
                let tol = if net.wino.is_some() { 5e-5 } else { 1e-5 };
                let what = format!("{spec:?} {h}x{w} wino {}", net.wino.is_some());
                assert_matches_reference(&c, &x, &res, tol, &what, |x, n, res, relu| {
                    conv(x, n, net, res, relu)
                });
            }
        }
    }
}
