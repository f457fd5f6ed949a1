//! A fast CPU forward pass of the re-ID network for x86-64 with AVX-512 BF16: every convolution is
//! an im2col GEMM whose operands are rounded to bfloat16 and multiplied with `vdpbf16ps` (two
//! multiply-adds per 32-bit lane, fp32 accumulation), activations kept channel-last. Twice the
//! arithmetic rate of fp32 FMA on the same registers; embeddings stay within cosine 0.999 of the
//! fp32 network (checked by the tests). [`FastNet::new`] returns `None` on CPUs without the
//! instructions, where [`crate::fast16`]'s i16 network (which shares [`forward`]), [`crate::fast32`]'s
//! fp32 one (which shares [`forward`] and [`chunk_gemm`]) or the burn network is used instead.

use rayon::prelude::*;

use crate::weights::{Block, ConvSpec, ConvWeights, ReidWeights, CROP_H, CROP_W, DIM};

/// Output pixels per micro-kernel call.
const MR: usize = 14;
/// Output channels per micro-kernel call (two 16-lane registers).
const NR: usize = 32;

/// Rounds an f32 to bfloat16 (round to nearest even).
#[inline]
fn bf16(x: f32) -> u16 {
    let b = x.to_bits();
    if x.is_nan() {
        return 0x7fc0;
    }
    ((b + 0x7fff + ((b >> 16) & 1)) >> 16) as u16
}

/// A convolution packed for the kernel: weights as bf16 pairs `[cout / NR][kpairs][NR]`.
struct Packed {
    spec: ConvSpec,
    kpairs: usize,
    w: Vec<u32>,
    bias: Vec<f32>,
}

impl Packed {
    fn new(c: &ConvWeights) -> Packed {
        let s = c.spec;
        assert_eq!(s.cout % NR, 0, "output channels must be a multiple of {NR}");
        let k = s.k * s.k * s.cin;
        let kpairs = k.div_ceil(2);
        // Flattened K order: (ky, kx, c), as im2col writes rows.
        let wk = |o: usize, kk: usize| -> u16 {
            if kk >= k {
                return 0;
            }
            let (tap, ci) = (kk / s.cin, kk % s.cin);
            let (ky, kx) = (tap / s.k, tap % s.k);
            bf16(c.weight[((o * s.cin + ci) * s.k + ky) * s.k + kx])
        };
        let tiles = s.cout / NR;
        let mut w = vec![0u32; tiles * kpairs * NR];
        for t in 0..tiles {
            for p in 0..kpairs {
                for j in 0..NR {
                    let o = t * NR + j;
                    w[(t * kpairs + p) * NR + j] =
                        wk(o, 2 * p) as u32 | (wk(o, 2 * p + 1) as u32) << 16;
                }
            }
        }
        Packed {
            spec: s,
            kpairs,
            w,
            bias: c.bias.clone(),
        }
    }
}

/// Channel-last activations of `n` images.
pub(crate) struct Act {
    /// Height.
    pub(crate) h: usize,
    /// Width.
    pub(crate) w: usize,
    /// Channels.
    pub(crate) c: usize,
    /// `n x h x w x c` values.
    pub(crate) data: Vec<f32>,
}

/// The kernel: `acc[r][..] = sum_p a[r][p] * w[p][..]` for MR rows (row stride `lda` pairs) and NR
/// channels, written to `out` rows (stride `ldo`) with bias and, if not null, the residual rows
/// `res` (same stride) added, then ReLU if `relu`, for the first `rows` rows.
#[target_feature(enable = "avx512f,avx512bf16")]
#[allow(clippy::too_many_arguments)]
unsafe fn kernel(
    kpairs: usize,
    a: *const u32,
    lda: usize,
    w: *const u32,
    bias: *const f32,
    out: *mut f32,
    ldo: usize,
    rows: usize,
    res: *const f32,
    relu: bool,
) {
    use std::arch::x86_64::*;
    let mut acc = [[_mm512_setzero_ps(); 2]; MR];
    let mut rp = [a; MR];
    for (r, p) in rp.iter_mut().enumerate() {
        // Rows past `rows` re-read the last valid row; their results are not stored.
        *p = a.add(r.min(rows - 1) * lda);
    }
    for p in 0..kpairs {
        let w0 =
            std::mem::transmute::<__m512i, __m512bh>(_mm512_loadu_si512(w.add(p * NR) as *const _));
        let w1 = std::mem::transmute::<__m512i, __m512bh>(_mm512_loadu_si512(
            w.add(p * NR + 16) as *const _
        ));
        for (accr, ap) in acc.iter_mut().zip(&rp) {
            let x = std::mem::transmute::<__m512i, __m512bh>(_mm512_set1_epi32(*ap.add(p) as i32));
            accr[0] = _mm512_dpbf16_ps(accr[0], x, w0);
            accr[1] = _mm512_dpbf16_ps(accr[1], x, w1);
        }
    }
    let b0 = _mm512_loadu_ps(bias);
    let b1 = _mm512_loadu_ps(bias.add(16));
    let zero = _mm512_setzero_ps();
    for (r, accr) in acc.iter().enumerate().take(rows) {
        let o = out.add(r * ldo);
        let mut v0 = _mm512_add_ps(accr[0], b0);
        let mut v1 = _mm512_add_ps(accr[1], b1);
        if !res.is_null() {
            v0 = _mm512_add_ps(v0, _mm512_loadu_ps(res.add(r * ldo)));
            v1 = _mm512_add_ps(v1, _mm512_loadu_ps(res.add(r * ldo + 16)));
        }
        if relu {
            v0 = _mm512_max_ps(v0, zero);
            v1 = _mm512_max_ps(v1, zero);
        }
        _mm512_storeu_ps(o, v0);
        _mm512_storeu_ps(o.add(16), v1);
    }
}

/// Output height and width of convolution `s` on `x`.
pub(crate) fn out_size(x: &Act, s: ConvSpec) -> (usize, usize) {
    (
        (x.h + 2 * s.pad() - s.k) / s.stride + 1,
        (x.w + 2 * s.pad() - s.k) / s.stride + 1,
    )
}

/// Calls `f(tap, pixel)` for every tap of convolution `s` at output row `mi` (image-major over an
/// `ho x wo` output) that falls inside `x`: `tap` = ky * k + kx, `pixel` the input pixel's index.
/// Taps in the zero padding are skipped.
#[inline]
pub(crate) fn taps(
    x: &Act,
    s: ConvSpec,
    (ho, wo): (usize, usize),
    mi: usize,
    mut f: impl FnMut(usize, usize),
) {
    let pad = s.pad() as isize;
    let (img, rem) = (mi / (ho * wo), mi % (ho * wo));
    let (oy, ox) = (rem / wo, rem % wo);
    for ky in 0..s.k {
        let iy = (oy * s.stride + ky) as isize - pad;
        if iy < 0 || iy >= x.h as isize {
            continue;
        }
        for kx in 0..s.k {
            let ix = (ox * s.stride + kx) as isize - pad;
            if ix < 0 || ix >= x.w as isize {
                continue;
            }
            f(ky * s.k + kx, (img * x.h + iy as usize) * x.w + ix as usize);
        }
    }
}

/// A micro-kernel: `k` multiply-add steps over MR rows of A (row stride `lda`) and one tile of NR
/// output channels, then bias, the residual rows (if not null) and ReLU (if asked), stored for the
/// first `rows` rows (output stride `ldo`).
pub(crate) type Kernel<A, W> = unsafe fn(
    usize,
    *const A,
    usize,
    *const W,
    *const f32,
    *mut f32,
    usize,
    usize,
    *const f32,
    bool,
);

/// One parallel chunk of a convolution's GEMM: `kernel` over every NR-channel weight tile of `w`
/// and every MR-row block of the chunk's `rows` im2col rows `a` (`k` units each), into `out`
/// (`rows x cout`), with the residual rows of `res` from row `m0` on.
///
/// # Safety
/// `kernel` must be runnable on this CPU, `a` must hold `rows * k` units, `w` `cout / nr` tiles of
/// `k * nr`, `bias` `cout` values, `out` `rows * cout` and `res`, if given, rows `m0..m0 + rows`.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn chunk_gemm<A, W>(
    kernel: Kernel<A, W>,
    (mr, nr): (usize, usize),
    k: usize,
    a: &[A],
    rows: usize,
    w: &[W],
    bias: &[f32],
    out: &mut [f32],
    cout: usize,
    res: Option<&Act>,
    m0: usize,
    relu: bool,
) {
    for t in 0..cout / nr {
        let wt = &w[t * k * nr..(t + 1) * k * nr];
        for r0 in (0..rows).step_by(mr) {
            // SAFETY: the kernel reads rows r0..r0+mr (clamped to `rows`) of `a` and one weight
            // tile, and writes min(mr, rows - r0) rows of `out` (the caller's sizes).
            unsafe {
                kernel(
                    k,
                    a.as_ptr().add(r0 * k),
                    k,
                    wt.as_ptr(),
                    bias.as_ptr().add(t * nr),
                    out.as_mut_ptr().add(r0 * cout + t * nr),
                    cout,
                    (rows - r0).min(mr),
                    res.map_or(std::ptr::null(), |r| {
                        r.data.as_ptr().add((m0 + r0) * cout + t * nr)
                    }),
                    relu,
                );
            }
        }
    }
}

/// Convolution (+bias, + `res` if given, then ReLU if `relu`) of `x` (channel-last f32) by `pc`;
/// output channel-last f32.
fn conv(x: &Act, n: usize, pc: &Packed, res: Option<&Act>, relu: bool) -> Act {
    let s = pc.spec;
    let (ho, wo) = out_size(x, s);
    let m = n * ho * wo;
    let cout = s.cout;
    let mut out = vec![0.0f32; m * cout];
    let kpairs = pc.kpairs;
    let even = x.c.is_multiple_of(2);
    // bf16 copy of the input: channel pairs as u32 (even channel counts), else single u16s.
    let (xp, xs): (Vec<u32>, Vec<u16>) = if even {
        (
            x.data
                .par_chunks_exact(2)
                .map(|q| bf16(q[0]) as u32 | (bf16(q[1]) as u32) << 16)
                .collect(),
            Vec::new(),
        )
    } else {
        (Vec::new(), x.data.iter().map(|&v| bf16(v)).collect())
    };
    // Rows per parallel chunk: about 256 KB of A, a multiple of MR.
    let chunk_blocks = ((256 * 1024) / (kpairs * MR * 4)).clamp(1, 64);
    let chunk_rows = chunk_blocks * MR;
    out.par_chunks_mut(chunk_rows * cout)
        .enumerate()
        .for_each(|(ci, out_chunk)| {
            let m0 = ci * chunk_rows;
            let rows = (m - m0).min(chunk_rows);
            // im2col, row-major [row][kpair]; out-of-image taps stay zero.
            let mut a = vec![0u32; rows * kpairs];
            let mut tmp = if even {
                Vec::new()
            } else {
                vec![0u16; 2 * kpairs]
            };
            for r in 0..rows {
                let arow = &mut a[r * kpairs..(r + 1) * kpairs];
                if !even {
                    tmp.iter_mut().for_each(|v| *v = 0);
                }
                taps(x, s, (ho, wo), m0 + r, |tap, px| {
                    if even {
                        let h = x.c / 2;
                        arow[tap * h..(tap + 1) * h].copy_from_slice(&xp[px * h..(px + 1) * h]);
                    } else {
                        tmp[tap * x.c..(tap + 1) * x.c]
                            .copy_from_slice(&xs[px * x.c..(px + 1) * x.c]);
                    }
                });
                if !even {
                    for (p, v) in arow.iter_mut().enumerate() {
                        *v = tmp[2 * p] as u32 | (tmp[2 * p + 1] as u32) << 16;
                    }
                }
            }
            // SAFETY: FastNet is only built when the CPU has avx512f and avx512bf16; `a` holds
            // `rows` rows of `kpairs` units and `pc.w` whole tiles of `kpairs * NR`.
            unsafe {
                chunk_gemm(
                    kernel,
                    (MR, NR),
                    kpairs,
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

/// 3x3 max pooling with stride 2 and padding 1 of `x` (`n` images).
pub(crate) fn maxpool3s2(x: &Act, n: usize) -> Act {
    let (ho, wo) = pooled_size(x.h, x.w);
    let c = x.c;
    let mut out = vec![0.0f32; n * ho * wo * c];
    out.par_chunks_mut(ho * wo * c)
        .zip(x.data.par_chunks(x.h * x.w * c))
        .for_each(|(o, img)| maxpool_image(img, x.h, x.w, c, o));
    Act {
        h: ho,
        w: wo,
        c,
        data: out,
    }
}

/// The output height and width of [`maxpool3s2`] on an `h x w` input.
pub(crate) fn pooled_size(h: usize, w: usize) -> (usize, usize) {
    ((h - 1) / 2 + 1, (w - 1) / 2 + 1)
}

/// [`maxpool3s2`] of one channel-last `h x w x c` image `x`, written to `out`.
pub(crate) fn maxpool_image(x: &[f32], h: usize, w: usize, c: usize, out: &mut [f32]) {
    let (ho, wo) = pooled_size(h, w);
    out.fill(f32::NEG_INFINITY);
    for oy in 0..ho {
        for ox in 0..wo {
            let dst = &mut out[(oy * wo + ox) * c..][..c];
            for ky in 0..3 {
                let iy = (2 * oy + ky) as isize - 1;
                if iy < 0 || iy >= h as isize {
                    continue;
                }
                for kx in 0..3 {
                    let ix = (2 * ox + kx) as isize - 1;
                    if ix < 0 || ix >= w as isize {
                        continue;
                    }
                    let src = &x[(iy as usize * w + ix as usize) * c..][..c];
                    dst.iter_mut().zip(src).for_each(|(d, &s)| *d = d.max(s));
                }
            }
        }
    }
}

thread_local! {
    /// Each thread's reusable f32 work buffer (see [`with_scratch`]).
    static SCRATCH_F32: std::cell::RefCell<Vec<f32>> = const { std::cell::RefCell::new(Vec::new()) };
    /// Each thread's reusable u32 work buffer (see [`with_scratch`]).
    static SCRATCH_U32: std::cell::RefCell<Vec<u32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// A type that has a per-thread reusable work buffer.
pub(crate) trait ScratchElem: Copy + Default + 'static {
    /// This thread's buffer of this type.
    fn key() -> &'static std::thread::LocalKey<std::cell::RefCell<Vec<Self>>>;
}

impl ScratchElem for f32 {
    fn key() -> &'static std::thread::LocalKey<std::cell::RefCell<Vec<f32>>> {
        &SCRATCH_F32
    }
}

impl ScratchElem for u32 {
    fn key() -> &'static std::thread::LocalKey<std::cell::RefCell<Vec<u32>>> {
        &SCRATCH_U32
    }
}

/// Runs `f` on `len` values of this thread's work buffer of `T`, which is grown when needed and
/// kept between calls, so a hot loop neither allocates nor zeroes it again. The values are left
/// from earlier use: `f` must write each one before it reads it. `f` must not call back into
/// rayon or into `with_scratch` for the same `T` (the buffer is borrowed while it runs).
pub(crate) fn with_scratch<T: ScratchElem, R>(len: usize, f: impl FnOnce(&mut [T]) -> R) -> R {
    T::key().with_borrow_mut(|buf| {
        if buf.len() < len {
            buf.resize(len, T::default());
        }
        f(&mut buf[..len])
    })
}

/// Packed weights whose first value sits on a 64-byte boundary, so that the AVX2 kernels can load
/// every 16-value row of a weight tile with aligned loads. (x86-64's generic tuning splits each
/// unaligned 256-bit load into two 128-bit halves, and the second half costs a shuffle on the
/// vector pipes the multiply-adds need.)
pub(crate) struct Aligned<T> {
    buf: Vec<T>,
    off: usize,
    len: usize,
}

impl<T: Copy + Default> Aligned<T> {
    /// `v`'s values, copied to a 64-byte boundary.
    pub(crate) fn new(v: &[T]) -> Aligned<T> {
        let size = std::mem::size_of::<T>().max(1);
        let spare = 64 / size;
        let mut buf = vec![T::default(); v.len() + spare];
        let off = buf.as_ptr().align_offset(64).min(spare);
        buf[off..off + v.len()].copy_from_slice(v);
        Aligned {
            buf,
            off,
            len: v.len(),
        }
    }
}

impl<T> std::ops::Deref for Aligned<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        &self.buf[self.off..self.off + self.len]
    }
}

/// A raw output pointer that tasks writing disjoint parts of one buffer share.
#[derive(Clone, Copy)]
pub(crate) struct OutPtr(pub(crate) *mut f32);
// SAFETY: every task writes only its own tiles and channels of the buffer (see `wino::conv` and
// `wino43::conv`).
unsafe impl Send for OutPtr {}
unsafe impl Sync for OutPtr {}

impl OutPtr {
    /// The pointer `i` values on (a method, so that closures capture the whole `OutPtr`).
    ///
    /// # Safety
    /// `i` must lie within the buffer's capacity.
    pub(crate) unsafe fn at(self, i: usize) -> *mut f32 {
        // SAFETY: the caller's.
        unsafe { self.0.add(i) }
    }
}

/// Tiles per chunk of a Winograd convolution whose transformed input takes `bytes` per tile and
/// position: one position's inputs of a chunk take about 96 KB; a multiple of `mr`, at most 120
/// tiles.
pub(crate) fn chunk_tiles(bytes: usize, mr: usize) -> usize {
    ((96 * 1024) / bytes / mr).clamp(1, 120 / mr) * mr
}

/// Whether this CPU has AVX2 and FMA (what the i16 and fp32 networks need).
pub(crate) fn avx2_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// A native network's packed layers: the stem and the residual blocks.
pub(crate) struct Layers<P> {
    /// The stem convolution.
    pub(crate) stem: P,
    /// The residual blocks, in order.
    pub(crate) blocks: Vec<Block<P>>,
}

impl<P> Layers<P> {
    /// Every convolution of `w` packed by `pack`.
    pub(crate) fn new(w: &ReidWeights, pack: impl Fn(&ConvWeights) -> P) -> Layers<P> {
        let (stem, blocks) = w.layers(pack);
        Layers { stem, blocks }
    }
}

/// The re-ID network on AVX-512 BF16 (see the module docs).
pub struct FastNet(Layers<Packed>);

impl FastNet {
    /// Packs the weights; `None` when this CPU lacks AVX-512 BF16.
    pub fn new(w: &ReidWeights) -> Option<FastNet> {
        let bf16 = std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bf16");
        bf16.then(|| FastNet(Layers::new(w, Packed::new)))
    }

    /// Embeds `n` normalised crops (`n x 3 x 128 x 64`, channel-major): `n x 512` L2-normalised.
    pub fn embed(&self, crops: &[f32], n: usize) -> Vec<f32> {
        forward_pooled(&self.0, crops, n, conv)
    }
}

/// [`forward`] with the stem run by `conv` and its max pool after it.
pub(crate) fn forward_pooled<P>(
    net: &Layers<P>,
    crops: &[f32],
    n: usize,
    conv: impl Fn(&Act, usize, &P, Option<&Act>, bool) -> Act,
) -> Vec<f32> {
    let stem_pool = |x: &Act, n: usize, p: &P| maxpool3s2(&conv(x, n, p, None, true), n);
    forward(net, crops, n, stem_pool, &conv)
}

/// The network's forward pass with `stem_pool` (the stem's convolution + bias + ReLU, then the
/// 3x3 stride-2 max pool) and `conv` (convolution + bias, + residual if given, then ReLU if
/// asked) for each later layer: channel-last input, stem and max pool, residual blocks, global
/// average pool and L2 normalisation. `n` normalised crops (`n x 3 x 128 x 64`, channel-major)
/// in, `n x 512` out.
pub(crate) fn forward<P>(
    net: &Layers<P>,
    crops: &[f32],
    n: usize,
    stem_pool: impl Fn(&Act, usize, &P) -> Act,
    conv: impl Fn(&Act, usize, &P, Option<&Act>, bool) -> Act,
) -> Vec<f32> {
    let plane = CROP_H * CROP_W;
    assert_eq!(crops.len(), n * 3 * plane, "crop buffer size");
    if n == 0 {
        return Vec::new();
    }
    // Channel-major to channel-last.
    let mut data = vec![0.0f32; n * plane * 3];
    data.par_chunks_mut(plane * 3)
        .zip(crops.par_chunks(plane * 3))
        .for_each(|(d, c)| {
            for px in 0..plane {
                for ch in 0..3 {
                    d[px * 3 + ch] = c[ch * plane + px];
                }
            }
        });
    let x = Act {
        h: CROP_H,
        w: CROP_W,
        c: 3,
        data,
    };
    let mut x = stem_pool(&x, n, &net.stem);
    for b in &net.blocks {
        let y = conv(&x, n, &b.conv1, None, true);
        let s = b.down.as_ref().map(|d| conv(&x, n, d, None, false));
        x = conv(&y, n, &b.conv2, Some(s.as_ref().unwrap_or(&x)), true);
    }
    // Global average pool and L2 normalisation.
    let hw = x.h * x.w;
    let mut out = vec![0.0f32; n * DIM];
    for img in 0..n {
        let o = &mut out[img * DIM..(img + 1) * DIM];
        for px in 0..hw {
            let src = &x.data[(img * hw + px) * x.c..][..x.c];
            o.iter_mut().zip(src).for_each(|(a, &b)| *a += b);
        }
        let norm = o.iter().map(|v| v * v).sum::<f32>().sqrt().max(1e-12);
        o.iter_mut().for_each(|v| *v /= norm);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::Aligned;

    #[test]
    fn aligned_buffers_start_on_64_bytes_and_hold_the_values() {
        for len in [0usize, 1, 15, 16, 17, 1000] {
            let v: Vec<u32> = (0..len as u32).map(|i| i * 7 + 1).collect();
            let a = Aligned::new(&v);
            assert_eq!(&a[..], &v[..], "length {len}");
            assert_eq!(a.as_ptr() as usize % 64, 0, "length {len}");
            let f: Vec<f32> = v.iter().map(|&x| x as f32 * 0.5).collect();
            let b = Aligned::new(&f);
            assert_eq!(&b[..], &f[..]);
            assert_eq!(b.as_ptr() as usize % 64, 0, "length {len}");
        }
    }
}
