//! Winograd F(4x4, 3x3) in fp32 for the fp32 network's 3x3 stride-1 convolutions: each 4 x 4
//! block of outputs comes from a 6 x 6 input patch in 36 products per input channel instead of
//! 144, so these layers need 4x fewer multiply-adds (F(2x2, 3x3) needs 2.25x fewer). The larger
//! tile's transforms multiply by up to 8, which fp32 absorbs but 16-bit integers would not, so this
//! is the fp32 network's form. The weight transform (G g G^T) is done in f64, the input (B^T d B)
//! and output (A^T m A) transforms in f32 with AVX2 + FMA; the 36 products are GEMMs on the fp32
//! direct path's kernel, blocked as in [`crate::wino`], and each chunk's output transforms (with
//! bias, residual and ReLU) run while its products are in the cache.

use crate::fast::{Act, Aligned};
use crate::fast32::{kernel, MR, NR};
use crate::weights::ConvWeights;
use crate::wino::{gemm_tasks, transform_inputs, transform_kernels};

/// Positions of a transformed tile (6 x 6).
const P: usize = 36;

/// A 3x3 stride-1 convolution packed for Winograd F(4x4, 3x3).
pub(crate) struct Wino43 {
    cin: usize,
    cout: usize,
    /// The transformed weights, `[36][cout / NR][cin][NR]`.
    w: Aligned<f32>,
    bias: Vec<f32>,
}

/// The weight transform's G (6 x 3), interpolation points 0, 1, -1, 2, -2 and infinity.
const G: [[f64; 3]; 6] = [
    [1.0 / 4.0, 0.0, 0.0],
    [-1.0 / 6.0, -1.0 / 6.0, -1.0 / 6.0],
    [-1.0 / 6.0, 1.0 / 6.0, -1.0 / 6.0],
    [1.0 / 24.0, 1.0 / 12.0, 1.0 / 6.0],
    [1.0 / 24.0, -1.0 / 12.0, 1.0 / 6.0],
    [0.0, 0.0, 1.0],
];

impl Wino43 {
    /// Packs `c` for Winograd, or `None` when it is not a 3x3 stride-1 convolution whose input
    /// channels are a multiple of 8 and output channels a multiple of [`NR`].
    pub(crate) fn new(c: &ConvWeights) -> Option<Wino43> {
        let u = transform_kernels(c, &G, 8, NR)?;
        let (cin, cout) = (c.spec.cin, c.spec.cout);
        let tiles = cout / NR;
        let mut w = vec![0.0f32; P * cout * cin];
        for xi in 0..P {
            for o in 0..cout {
                let (t, j) = (o / NR, o % NR);
                for ci in 0..cin {
                    w[((xi * tiles + t) * cin + ci) * NR + j] =
                        u[(xi * cout + o) * cin + ci] as f32;
                }
            }
        }
        Some(Wino43 {
            cin,
            cout,
            w: Aligned::new(&w),
            bias: c.bias.clone(),
        })
    }

    /// Whether this packing can run on `x` (its channels, and a height and width that are
    /// multiples of 4).
    pub(crate) fn fits(&self, x: &Act) -> bool {
        x.c == self.cin && x.h.is_multiple_of(4) && x.w.is_multiple_of(4)
    }
}

/// `B^T` applied to six vectors (a column or a row of the tile), in place.
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn bt6(d: [std::arch::x86_64::__m256; 6]) -> [std::arch::x86_64::__m256; 6] {
    use std::arch::x86_64::*;
    let four = _mm256_set1_ps(4.0);
    let five = _mm256_set1_ps(5.0);
    let two = _mm256_set1_ps(2.0);
    let t0 = _mm256_fnmadd_ps(four, d[2], d[4]); // d4 - 4 d2
    let t1 = _mm256_fnmadd_ps(four, d[1], d[3]); // d3 - 4 d1
    let t2 = _mm256_sub_ps(d[4], d[2]); // d4 - d2
    let t3 = _mm256_mul_ps(two, _mm256_sub_ps(d[3], d[1])); // 2 (d3 - d1)
    [
        _mm256_fmadd_ps(four, d[0], _mm256_fnmadd_ps(five, d[2], d[4])),
        _mm256_add_ps(t0, t1),
        _mm256_sub_ps(t0, t1),
        _mm256_add_ps(t2, t3),
        _mm256_sub_ps(t2, t3),
        _mm256_fmadd_ps(four, d[1], _mm256_fnmadd_ps(five, d[3], d[5])),
    ]
}

/// `A^T` applied to six vectors: four results.
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn at6(m: [std::arch::x86_64::__m256; 6]) -> [std::arch::x86_64::__m256; 4] {
    use std::arch::x86_64::*;
    let a = _mm256_add_ps(m[1], m[2]);
    let b = _mm256_sub_ps(m[1], m[2]);
    let c = _mm256_add_ps(m[3], m[4]);
    let d = _mm256_sub_ps(m[3], m[4]);
    [
        _mm256_add_ps(_mm256_add_ps(m[0], a), c),
        _mm256_fmadd_ps(_mm256_set1_ps(2.0), d, b),
        _mm256_fmadd_ps(_mm256_set1_ps(4.0), c, a),
        _mm256_add_ps(_mm256_fmadd_ps(_mm256_set1_ps(8.0), d, b), m[5]),
    ]
}

/// The input transform of one tile for 8 channels: `d` the 6 x 6 patch's pointers to 8 f32 values
/// each (row-major, null for a pixel in the padding), `v` the 36 outputs' pointers (position `xi`
/// at `v + xi * stride`).
#[target_feature(enable = "avx2,fma")]
unsafe fn input_tile(d: &[*const f32; P], v: *mut f32, stride: usize) {
    use std::arch::x86_64::*;
    let mut x = [_mm256_setzero_ps(); P];
    for (xi, p) in x.iter_mut().zip(d) {
        if !p.is_null() {
            *xi = _mm256_loadu_ps(*p);
        }
    }
    // W = B^T d: the columns' combinations of rows.
    let mut w = [_mm256_setzero_ps(); P];
    for j in 0..6 {
        let col = bt6(std::array::from_fn(|i| x[i * 6 + j]));
        for (i, c) in col.into_iter().enumerate() {
            w[i * 6 + j] = c;
        }
    }
    // V = W B: the same combinations of each row's columns.
    for i in 0..6 {
        let row = bt6(std::array::from_fn(|j| w[i * 6 + j]));
        for (j, r) in row.into_iter().enumerate() {
            _mm256_storeu_ps(v.add((i * 6 + j) * stride), r);
        }
    }
}

/// The output transform of one tile for 8 channels: `m` the 36 products' pointers (position `xi`
/// at `m + xi * stride`), plus `bias`, plus the residual (if `res[k]` is not null), ReLU if
/// `relu`, stored to the 4 x 4 outputs `out[k]` (row-major).
#[target_feature(enable = "avx2,fma")]
unsafe fn output_tile(
    m: *const f32,
    stride: usize,
    bias: *const f32,
    out: &[*mut f32; 16],
    res: &[*const f32; 16],
    relu: bool,
) {
    use std::arch::x86_64::*;
    // Z = A^T m: the columns' combinations of rows, 4 x 6.
    let mut z = [_mm256_setzero_ps(); 24];
    for j in 0..6 {
        let col = at6(std::array::from_fn(|i| {
            _mm256_loadu_ps(m.add((i * 6 + j) * stride))
        }));
        for (i, c) in col.into_iter().enumerate() {
            z[i * 6 + j] = c;
        }
    }
    let b = _mm256_loadu_ps(bias);
    let zero = _mm256_setzero_ps();
    for i in 0..4 {
        let row = at6(std::array::from_fn(|j| z[i * 6 + j]));
        for (j, mut v) in row.into_iter().enumerate() {
            let k = i * 4 + j;
            v = _mm256_add_ps(v, b);
            if !res[k].is_null() {
                v = _mm256_add_ps(v, _mm256_loadu_ps(res[k]));
            }
            if relu {
                v = _mm256_max_ps(v, zero);
            }
            _mm256_storeu_ps(out[k], v);
        }
    }
}

/// Convolution (+bias, + `res` if given, then ReLU if `relu`) of `x` (`n` images, for which
/// [`Wino43::fits`] holds) by `wp`; output channel-last f32. First every tile's input transform,
/// in chunks of tiles; then one task per chunk and NR output channels runs the 36 GEMMs of that
/// chunk (each position's weights, read once, serve every tile of the chunk) and its output
/// transforms.
pub(crate) fn conv(x: &Act, n: usize, wp: &Wino43, res: Option<&Act>, relu: bool) -> Act {
    let (h, w, cin, cout) = (x.h, x.w, wp.cin, wp.cout);
    let ntiles = cout / NR;
    let per = crate::fast::chunk_tiles(4 * cin, MR);
    // The transformed inputs, [36][its tiles][cin] per chunk.
    let v = transform_inputs::<f32, f32, P>(
        &x.data,
        (h, w, cin),
        n,
        4,
        per,
        (8, 8),
        |d, dst, stride| {
            // SAFETY: Wino43 is only used by Fp32Net, built only when the CPU has avx2 and fma; the
            // 36 reads and writes of 8 values are the ones transform_inputs vouches for.
            unsafe { input_tile(d, dst, stride) }
        },
    );
    let zeros = [0.0f32; NR];
    let data = gemm_tasks::<16>(
        (n, h, w, cout),
        4,
        P,
        per,
        res,
        |xi, t, (r0, rows), b, nb, dst| {
            // SAFETY: as for the direct path's kernel (fast32::conv): it reads rows b..b+MR of
            // position xi's inputs in this chunk of `v` (clamped to `nb`), one weight tile and NR
            // zero biases, and writes `nb` rows of NR values at `dst`.
            unsafe {
                kernel(
                    cin,
                    v[(P * r0 + xi * rows + b) * cin..].as_ptr(),
                    cin,
                    wp.w[(xi * ntiles + t) * cin * NR..].as_ptr(),
                    zeros.as_ptr(),
                    dst,
                    NR,
                    nb,
                    std::ptr::null(),
                    false,
                );
            }
        },
        |prod, stride, c0, out, res| {
            // SAFETY: avx2 and fma as above; the reads and writes gemm_tasks vouches for, and 8
            // biases.
            unsafe { output_tile(prod, stride, wp.bias.as_ptr().add(c0), out, res, relu) }
        },
    );
    Act {
        h,
        w,
        c: cout,
        data,
    }
}
