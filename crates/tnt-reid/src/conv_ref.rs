//! Test helpers for the native networks' convolutions: random inputs and weights, and the
//! convolution in f64 straight from its definition.

use crate::fast::{out_size, Act};
use crate::weights::{ConvSpec, ConvWeights};

/// A tiny deterministic generator of values in [-1, 1).
pub(crate) fn lcg(seed: &mut u64) -> f32 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
}

/// A random convolution of shape `spec`, weights in [-0.1, 0.1), biases in [-0.5, 0.5).
pub(crate) fn random_conv(spec: ConvSpec, seed: &mut u64) -> ConvWeights {
    let kk = spec.cin * spec.k * spec.k;
    ConvWeights {
        spec,
        weight: (0..spec.cout * kk).map(|_| 0.1 * lcg(seed)).collect(),
        bias: (0..spec.cout).map(|_| 0.5 * lcg(seed)).collect(),
    }
}

/// The convolution in f64, straight from its definition, with the residual and ReLU.
pub(crate) fn reference(
    x: &Act,
    n: usize,
    c: &ConvWeights,
    res: Option<&Act>,
    relu: bool,
) -> Vec<f64> {
    let s = c.spec;
    let (ho, wo) = out_size(x, s);
    let pad = s.pad() as isize;
    let mut out = vec![0.0f64; n * ho * wo * s.cout];
    for img in 0..n {
        for oy in 0..ho {
            for ox in 0..wo {
                for o in 0..s.cout {
                    let mut v = c.bias[o] as f64;
                    for ky in 0..s.k {
                        for kx in 0..s.k {
                            let iy = (oy * s.stride + ky) as isize - pad;
                            let ix = (ox * s.stride + kx) as isize - pad;
                            if iy < 0 || ix < 0 || iy >= x.h as isize || ix >= x.w as isize {
                                continue;
                            }
                            let px = (img * x.h + iy as usize) * x.w + ix as usize;
                            for ci in 0..s.cin {
                                v += x.data[px * s.cin + ci] as f64
                                    * c.weight[((o * s.cin + ci) * s.k + ky) * s.k + kx] as f64;
                            }
                        }
                    }
                    let at = ((img * ho + oy) * wo + ox) * s.cout + o;
                    if let Some(r) = res {
                        v += r.data[at] as f64;
                    }
                    out[at] = if relu { v.max(0.0) } else { v };
                }
            }
        }
    }
    out
}

/// A convolution test case: random weights of `spec`, three `h x w` images of magnitudes 1, 30
/// and 0.02 (each gets its own scale in the i16 network), and a random residual of the output's
/// shape.
pub(crate) fn case(h: usize, w: usize, spec: ConvSpec, seed: &mut u64) -> (ConvWeights, Act, Act) {
    let n = 3;
    let c = random_conv(spec, seed);
    let cin = spec.cin;
    let x = Act {
        h,
        w,
        c: cin,
        data: (0..n * h * w * cin)
            .map(|i| [1.0, 30.0, 0.02][i / (h * w * cin)] * lcg(seed))
            .collect(),
    };
    let (ho, wo) = out_size(&x, spec);
    let res = Act {
        h: ho,
        w: wo,
        c: spec.cout,
        data: (0..n * ho * wo * spec.cout).map(|_| lcg(seed)).collect(),
    };
    (c, x, res)
}

/// Asserts that `conv(x, 3, res, relu)`, plain and with the residual and ReLU, has the output's
/// shape and lies within `tol` times each image's largest output of the f64 reference; `what`
/// names the case in a failure.
pub(crate) fn assert_matches_reference(
    c: &ConvWeights,
    x: &Act,
    res: &Act,
    tol: f64,
    what: &str,
    conv: impl Fn(&Act, usize, Option<&Act>, bool) -> Act,
) {
    let n = 3;
    let (ho, wo) = out_size(x, c.spec);
    let cout = c.spec.cout;
    for (res, relu) in [(None, false), (Some(res), true)] {
        let want = reference(x, n, c, res, relu);
        let got = conv(x, n, res, relu);
        assert_eq!((got.h, got.w, got.c), (ho, wo, cout), "{what}");
        let per = ho * wo * cout;
        for img in 0..n {
            let want = &want[img * per..(img + 1) * per];
            let got = &got.data[img * per..(img + 1) * per];
            let top = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let err = want
                .iter()
                .zip(got)
                .fold(0.0f64, |m, (a, &b)| m.max((a - b as f64).abs()));
            assert!(err <= tol * top, "{what} image {img}: error {err} of {top}");
        }
    }
}
