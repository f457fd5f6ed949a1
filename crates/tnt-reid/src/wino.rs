//! Winograd F(2x2, 3x3) for the i16 network's 3x3 stride-1 convolutions: each 2 x 2 block of
//! outputs comes from a 4 x 4 input patch in 16 products per channel pair instead of 36, so these
//! layers (88% of the network's multiply-adds) need 2.25x fewer. The input transform (B^T d B)
//! adds and subtracts only, so it runs exactly on the quantised i16 activations (at most 4 x
//! [`A_MAX`]); the weight transform (G g G^T) is done in f64 and then quantised per position and
//! output channel with the same overflow-free bound as the direct path. The 16 products are i16
//! GEMMs on the direct path's kernel; the output transform (A^T m A), bias, residual and ReLU run
//! in f32. Each tile belongs to one image and keeps its image's scale, so a crop's embedding still
//! does not depend on its batch. The whole layer's input transforms come first; then each task
//! takes a chunk of tiles and NR output channels, runs its 16 GEMMs (each position's weights read
//! once for the chunk) and the chunk's output transforms while its products are in the cache.

use rayon::prelude::*;

use crate::fast::{chunk_tiles, with_scratch, Act, Aligned, OutPtr};
use crate::fast16::{kernel, weight_scale, A_MAX, MR, NR};
use crate::weights::ConvWeights;

/// The largest magnitude of a transformed activation: each is a +-1 sum of at most 4 inputs.
const V_MAX: f32 = 4.0 * A_MAX;

/// A 3x3 stride-1 convolution packed for Winograd F(2x2, 3x3).
pub(crate) struct Wino {
    cin: usize,
    cout: usize,
    /// i16 channel pairs of the transformed weights, `[16][cout / NR][cin / 2][NR]`.
    pub(crate) w: Aligned<u32>,
    /// Dequantisation scale per position and output channel, `[16][cout]`.
    scale: Vec<f32>,
    bias: Vec<f32>,
}

/// The weight transform's G (4 x 3).
const G: [[f64; 3]; 4] = [
    [1.0, 0.0, 0.0],
    [0.5, 0.5, 0.5],
    [0.5, -0.5, 0.5],
    [0.0, 0.0, 1.0],
];

/// The transformed kernels `U = G g G^T` (`gm`: the transform's `S` rows) of the 3x3 stride-1
/// convolution `c`, laid out `u[(xi * cout + o) * cin + ci]` for the `S * S` positions `xi`, or
/// `None` unless its input channels are a multiple of `cin_step` and its output channels of
/// `cout_step`.
pub(crate) fn transform_kernels<const S: usize>(
    c: &ConvWeights,
    gm: &[[f64; 3]; S],
    cin_step: usize,
    cout_step: usize,
) -> Option<Vec<f64>> {
    let s = c.spec;
    if s.k != 3
        || s.stride != 1
        || !s.cin.is_multiple_of(cin_step)
        || !s.cout.is_multiple_of(cout_step)
    {
        return None;
    }
    let (cin, cout) = (s.cin, s.cout);
    let mut u = vec![0.0f64; S * S * cout * cin];
    for o in 0..cout {
        for ci in 0..cin {
            let g: [f64; 9] = std::array::from_fn(|k| c.weight[(o * cin + ci) * 9 + k] as f64);
            for (xi, v) in transform_kernel(&g, gm).into_iter().enumerate() {
                u[(xi * cout + o) * cin + ci] = v;
            }
        }
    }
    Some(u)
}

/// The transformed 3x3 kernel `U = G g G^T` for a transform `G` of `S` rows, row-major `S x S`.
fn transform_kernel<const S: usize>(g: &[f64; 9], gm: &[[f64; 3]; S]) -> Vec<f64> {
    let t: Vec<[f64; 3]> = gm
        .iter()
        .map(|gi| std::array::from_fn(|j| (0..3).map(|k| gi[k] * g[k * 3 + j]).sum()))
        .collect();
    let mut u = vec![0.0f64; S * S];
    for i in 0..S {
        for j in 0..S {
            u[i * S + j] = (0..3).map(|k| t[i][k] * gm[j][k]).sum();
        }
    }
    u
}

impl Wino {
    /// Packs `c` for Winograd, or `None` when it is not a 3x3 stride-1 convolution whose input
    /// channels are a multiple of 16 and output channels a multiple of [`NR`].
    pub(crate) fn new(c: &ConvWeights) -> Option<Wino> {
        let u = transform_kernels(c, &G, 16, NR)?;
        let (cin, cout) = (c.spec.cin, c.spec.cout);
        // Per position and channel, as the direct path, against transformed inputs of at most
        // V_MAX.
        let scale: Vec<f32> = u
            .chunks_exact(cin)
            .map(|row| weight_scale(row.iter().copied(), cin, V_MAX))
            .collect();
        let cpairs = cin / 2;
        let tiles = cout / NR;
        let q = |xi: usize, o: usize, ci: usize| -> u32 {
            let sc = scale[xi * cout + o] as f64;
            ((u[(xi * cout + o) * cin + ci] / sc).round_ties_even() as i16 as u16) as u32
        };
        let mut w = vec![0u32; 16 * tiles * cpairs * NR];
        for xi in 0..16 {
            for t in 0..tiles {
                for p in 0..cpairs {
                    for j in 0..NR {
                        let o = t * NR + j;
                        w[((xi * tiles + t) * cpairs + p) * NR + j] =
                            q(xi, o, 2 * p) | q(xi, o, 2 * p + 1) << 16;
                    }
                }
            }
        }
        Some(Wino {
            cin,
            cout,
            w: Aligned::new(&w),
            scale,
            bias: c.bias.clone(),
        })
    }

    /// Whether this packing can run on `x` (its channels, and an even height and width).
    pub(crate) fn fits(&self, x: &Act) -> bool {
        x.c == self.cin && x.h.is_multiple_of(2) && x.w.is_multiple_of(2)
    }
}

/// The input transform of one tile for 16 channels: `d` are the 4 x 4 patch's rows of 16 i16
/// values (row-major, a null pointer for a pixel in the padding), `v` the 16 outputs' row
/// pointers (position `xi` at `v + xi * stride`).
#[target_feature(enable = "avx2")]
unsafe fn input_tile(d: &[*const u16; 16], v: *mut u32, stride: usize) {
    use std::arch::x86_64::*;
    let ld = |p: *const u16| {
        if p.is_null() {
            _mm256_setzero_si256()
        } else {
            _mm256_loadu_si256(p as *const __m256i)
        }
    };
    let mut x = [_mm256_setzero_si256(); 16];
    for (xi, p) in x.iter_mut().zip(d) {
        *xi = ld(*p);
    }
    // W = B^T d, row combinations: r0 = d0 - d2, r1 = d1 + d2, r2 = d2 - d1, r3 = d1 - d3.
    let mut w = [_mm256_setzero_si256(); 16];
    for j in 0..4 {
        let (d0, d1, d2, d3) = (x[j], x[4 + j], x[8 + j], x[12 + j]);
        w[j] = _mm256_sub_epi16(d0, d2);
        w[4 + j] = _mm256_add_epi16(d1, d2);
        w[8 + j] = _mm256_sub_epi16(d2, d1);
        w[12 + j] = _mm256_sub_epi16(d1, d3);
    }
    // V = W B, the same combinations of columns.
    for i in 0..4 {
        let (w0, w1, w2, w3) = (w[4 * i], w[4 * i + 1], w[4 * i + 2], w[4 * i + 3]);
        let out = [
            _mm256_sub_epi16(w0, w2),
            _mm256_add_epi16(w1, w2),
            _mm256_sub_epi16(w2, w1),
            _mm256_sub_epi16(w1, w3),
        ];
        for (j, o) in out.into_iter().enumerate() {
            _mm256_storeu_si256(v.add((4 * i + j) * stride) as *mut __m256i, o);
        }
    }
}

/// The output transform of one tile for 8 channels: `m` the 16 products' pointers (position
/// `xi` at `m + xi * stride`), plus `bias`, plus the residual (if `res[k]` is not null), ReLU if
/// `relu`, stored to the 2 x 2 outputs `out[k]` (row-major).
#[target_feature(enable = "avx2")]
unsafe fn output_tile(
    m: *const f32,
    stride: usize,
    bias: *const f32,
    out: [*mut f32; 4],
    res: [*const f32; 4],
    relu: bool,
) {
    use std::arch::x86_64::*;
    let mut x = [_mm256_setzero_ps(); 16];
    for (xi, v) in x.iter_mut().enumerate() {
        *v = _mm256_loadu_ps(m.add(xi * stride));
    }
    // Z = A^T m: z0 = m0 + m1 + m2, z1 = m1 - m2 - m3 (rows).
    let mut z = [_mm256_setzero_ps(); 8];
    for j in 0..4 {
        let (m0, m1, m2, m3) = (x[j], x[4 + j], x[8 + j], x[12 + j]);
        z[j] = _mm256_add_ps(_mm256_add_ps(m0, m1), m2);
        z[4 + j] = _mm256_sub_ps(_mm256_sub_ps(m1, m2), m3);
    }
    let b = _mm256_loadu_ps(bias);
    let zero = _mm256_setzero_ps();
    for i in 0..2 {
        let (z0, z1, z2, z3) = (z[4 * i], z[4 * i + 1], z[4 * i + 2], z[4 * i + 3]);
        let y = [
            _mm256_add_ps(_mm256_add_ps(z0, z1), z2),
            _mm256_sub_ps(_mm256_sub_ps(z1, z2), z3),
        ];
        for (j, mut v) in y.into_iter().enumerate() {
            let k = 2 * i + j;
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
/// [`Wino::fits`] holds) by `wp`, given its quantised values `xq` (i16 bits, channel-last, in
/// `x`'s layout) and each image's scale `iscale`; output channel-last f32. First every tile's
/// input transform, in chunks of tiles; then one task per chunk and NR output channels runs the 16
/// GEMMs of that chunk (each position's weights, read once, serve every tile of the chunk) and its
/// output transforms.
pub(crate) fn conv(
    x: &Act,
    n: usize,
    wp: &Wino,
    xq: &[u16],
    iscale: &[f32],
    res: Option<&Act>,
    relu: bool,
) -> Act {
    let (h, w, cin, cout) = (x.h, x.w, wp.cin, wp.cout);
    let tpi = (h / 2) * (w / 2);
    let cpairs = cin / 2;
    let ntiles = cout / NR;
    let per = chunk_tiles(4 * cpairs, MR);
    // The transformed inputs, [16][its tiles][cpairs] per chunk.
    let v =
        transform_inputs::<u16, u32, 16>(xq, (h, w, cin), n, 2, per, (16, 8), |d, dst, stride| {
            // SAFETY: Wino is only used by I16Net, built only when the CPU has avx2; the 16 reads of
            // 16 values and the 16 writes of 8 words are the ones transform_inputs vouches for.
            unsafe { input_tile(d, dst, stride) }
        });
    let zeros = [0.0f32; NR];
    let data = gemm_tasks::<4>(
        (n, h, w, cout),
        2,
        16,
        per,
        res,
        |xi, t, (r0, rows), b, nb, dst| {
            // Each row's activation scale: its tile's image's (rows past `nb` are not stored),
            // with one division per block.
            let first = r0 + b;
            let mut img = first / tpi;
            let rs: [f32; MR] = std::array::from_fn(|i| {
                while first + i.min(nb - 1) >= (img + 1) * tpi {
                    img += 1;
                }
                iscale[img]
            });
            // SAFETY: as for the direct path's kernel (fast16::conv): it reads rows b..b+MR of
            // position xi's inputs in this chunk of `v` (clamped to `nb`), one weight tile, the
            // row scales of the rows it stores and NR channel scales and zero biases, and writes
            // `nb` rows of NR values at `dst`.
            unsafe {
                kernel(
                    cpairs,
                    v[(16 * r0 + xi * rows + b) * cpairs..].as_ptr(),
                    cpairs,
                    wp.w[(xi * ntiles + t) * cpairs * NR..].as_ptr(),
                    rs.as_ptr(),
                    wp.scale.as_ptr().add(xi * cout + t * NR),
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
            // SAFETY: avx2 as above; the reads and writes gemm_tasks vouches for, and 8 biases.
            unsafe { output_tile(prod, stride, wp.bias.as_ptr().add(c0), *out, *res, relu) }
        },
    );
    Act {
        h,
        w,
        c: cout,
        data,
    }
}

/// The GEMM and output stage of a Winograd convolution of `n` images (`h x w`, `cout` output
/// channels) in `m x m` output tiles (`T` = m * m pixels) with `positions` transformed positions,
/// after [`transform_inputs`] in chunks of `per` tiles: one task per chunk and NR output channels.
/// For each position `xi` and block of rows `b..b + nb` (nb <= MR) of the chunk that starts at
/// tile `r0` and holds `rows` tiles, `gemm(xi, t, (r0, rows), b, nb, dst)` must write those rows'
/// products for the channels `t * NR..` at `dst` (NR values per row). Then, for each of the
/// chunk's tiles and each 8 of its channels from `c0`, `output(prod, stride, c0, out, res)` gets
/// the tile's first product (position stride `stride`) and its pixels' output (and residual, or
/// null) pointers at `c0`, and must write those 8 channels of every pixel. Returns the output,
/// channel-last.
pub(crate) fn gemm_tasks<const T: usize>(
    (n, h, w, cout): (usize, usize, usize, usize),
    m: usize,
    positions: usize,
    per: usize,
    res: Option<&Act>,
    gemm: impl Fn(usize, usize, (usize, usize), usize, usize, *mut f32) + Sync,
    output: impl Fn(*const f32, usize, usize, &[*mut f32; T], &[*const f32; T]) + Sync,
) -> Vec<f32> {
    assert_eq!(m * m, T, "an {m} x {m} tile has {} pixels", m * m);
    let (th, tw) = (h / m, w / m);
    let tiles = n * th * tw;
    let chunks = tiles.div_ceil(per);
    let ntiles = cout / NR;
    let len = n * h * w * cout;
    // Not zeroed: every value is written by an output call below (the tiles cover the images, h
    // and w being multiples of m), before `set_len` at the end.
    let mut out: Vec<f32> = Vec::with_capacity(len);
    let base = OutPtr(out.as_mut_ptr());
    (0..chunks * ntiles).into_par_iter().for_each(|task| {
        let (c, t) = (task / ntiles, task % ntiles);
        let r0 = c * per;
        let rows = (tiles - r0).min(per);
        // The chunk's products for these NR channels, [positions][rows][NR]; every value is
        // written by `gemm` before `output` reads it.
        with_scratch(positions * rows * NR, |prod: &mut [f32]| {
            for xi in 0..positions {
                for b in (0..rows).step_by(MR) {
                    let dst = prod[(xi * rows + b) * NR..].as_mut_ptr();
                    gemm(xi, t, (r0, rows), b, (rows - b).min(MR), dst);
                }
            }
            for r in 0..rows {
                let (img, ty, tx) = tile_at(r0 + r, th, tw);
                // The tile's pixels' offsets in the output (and the residual).
                let at: [usize; T] = std::array::from_fn(|k| {
                    ((img * h + m * ty + k / m) * w + m * tx + k % m) * cout
                });
                for half in 0..NR / 8 {
                    let c0 = t * NR + half * 8;
                    // SAFETY: the tile's pixels' channels c0..c0 + 8 lie inside `out`'s capacity
                    // (and `res`, laid out as the output). No other task writes them: tasks differ
                    // in their tiles or their channels.
                    let outp = at.map(|o| unsafe { base.at(o + c0) });
                    let resp =
                        at.map(|o| res.map_or(std::ptr::null(), |x| x.data[o + c0..].as_ptr()));
                    output(
                        prod[r * NR + half * 8..].as_ptr(),
                        rows * NR,
                        c0,
                        &outp,
                        &resp,
                    );
                }
            }
        })
    });
    // SAFETY: the tasks above wrote all `len` values (see the comment at `out`).
    unsafe { out.set_len(len) };
    out
}

/// The input transforms of every tile of `n` images (`h x w`, `c` channel-last values per pixel
/// in `x`) for outputs in `m x m` tiles, chunk by chunk (`per` tiles each), each chunk laid out
/// `[N][its tiles][c / block * units]`. For each tile and each block of `block` input values,
/// `transform(d, dst, stride)` gets the `s x s` patch's pointers (s = m + 2, N = s * s, row-major,
/// one pixel of padding, null for a pixel in it) moved to that block, and must write `units`
/// values at `dst + xi * stride` for every position `xi`. Every value of the result is written
/// that way.
pub(crate) fn transform_inputs<T: Sync, U: Send, const N: usize>(
    x: &[T],
    (h, w, c): (usize, usize, usize),
    n: usize,
    m: usize,
    per: usize,
    (block, units): (usize, usize),
    transform: impl Fn(&[*const T; N], *mut U, usize) + Sync,
) -> Vec<U> {
    let s = m + 2;
    assert_eq!(s * s, N, "an {m} x {m} tile needs a {s} x {s} patch");
    assert!(c.is_multiple_of(block) && h.is_multiple_of(m) && w.is_multiple_of(m));
    let (th, tw) = (h / m, w / m);
    let tiles = n * th * tw;
    let row = c / block * units;
    let len = N * tiles * row;
    let mut v: Vec<U> = Vec::with_capacity(len);
    v.spare_capacity_mut()[..len]
        .par_chunks_mut(N * per * row)
        .enumerate()
        .for_each(|(ci, vc)| {
            let r0 = ci * per;
            let rows = (tiles - r0).min(per);
            let vc = vc.as_mut_ptr().cast::<U>();
            for r in 0..rows {
                let (img, ty, tx) = tile_at(r0 + r, th, tw);
                let mut d = [std::ptr::null::<T>(); N];
                for (k, p) in d.iter_mut().enumerate() {
                    let iy = (m * ty + k / s) as isize - 1;
                    let ix = (m * tx + k % s) as isize - 1;
                    if iy >= 0 && iy < h as isize && ix >= 0 && ix < w as isize {
                        let px = (img * h + iy as usize) * w + ix as usize;
                        *p = x[px * c..].as_ptr();
                    }
                }
                for cb in 0..c / block {
                    let mut dc = d;
                    for p in dc.iter_mut().filter(|p| !p.is_null()) {
                        // SAFETY: the pixel's c values lie in `x`, cb * block + block <= c.
                        *p = unsafe { p.add(cb * block) };
                    }
                    // SAFETY: tile r's block cb starts at r * row + cb * units of this chunk,
                    // whose positions lie rows * row apart: the writes stay inside the chunk.
                    transform(&dc, unsafe { vc.add(r * row + cb * units) }, rows * row);
                }
            }
        });
    // SAFETY: the chunks above wrote all `len` values (the transforms' contract).
    unsafe { v.set_len(len) };
    v
}

/// The image, tile row and tile column of tile `t` (image-major, `th x tw` tiles per image).
pub(crate) fn tile_at(t: usize, th: usize, tw: usize) -> (usize, usize, usize) {
    let (img, rem) = (t / (th * tw), t % (th * tw));
    (img, rem / tw, rem % tw)
}
